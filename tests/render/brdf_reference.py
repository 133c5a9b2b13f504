"""An independent numpy evaluation of glTF 2.0's metallic-roughness BRDF (the specification's
Appendix B) and the sRGB transfer functions, for checking rendered pixels."""

from __future__ import annotations

import numpy as np


def srgb_decode(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def srgb_encode(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def brdf(n, light, v, base, metallic, roughness):
    """glTF 2.0 Appendix B for unit vectors (..., 3): f = f_diffuse + f_specular with
    f_diffuse = (1 - F) c_diff / pi, f_specular = F D G / (4 |N.L| |N.V|)."""
    dot = lambda a, b: np.sum(a * b, axis=-1, keepdims=True)  # noqa: E731
    h = light + v
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    alpha2 = (roughness ** 2) ** 2
    n_l, n_v = np.clip(dot(n, light), 0, 1), np.abs(dot(n, v))
    n_h, v_h = np.clip(dot(n, h), 0, 1), np.clip(dot(v, h), 0, 1)
    c_diff = base * (1 - metallic)
    f0 = 0.04 * (1 - metallic) + base * metallic
    fresnel = f0 + (1 - f0) * (1 - v_h) ** 5
    d = alpha2 / (np.pi * (n_h ** 2 * (alpha2 - 1) + 1) ** 2)
    # height-correlated Smith: G / (4 N.L N.V) = 0.5 / (N.L sqrt(..V) + N.V sqrt(..L))
    g = 2 * n_l * n_v / (n_l * np.sqrt(alpha2 + (1 - alpha2) * n_v ** 2)
                         + n_v * np.sqrt(alpha2 + (1 - alpha2) * n_l ** 2))
    specular = fresnel * d * g / np.maximum(4 * n_l * n_v, 1e-12)
    return (1 - fresnel) * c_diff / np.pi + specular, n_l
