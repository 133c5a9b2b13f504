"""Choosing a clip (by name, a unique part of its name, or index: ``sinewy-anim --clip``,
``Animator.play``, the viewer) and the decoded clips every player shares.

``decoded(clip)`` decodes a clip once per process (``sinewy.core.tracks.DecodedClip``, immutable):
every ``Animator`` and ``ClipSampler`` playing it reads the same arrays and keeps only its own
cursor and time, as ozz-animation's immutable ``Animation`` with a sampling context per player.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

from sinewy.core.assets import Asset, Clip
from sinewy.core.errors import SinewyError
from sinewy.core.tracks import DecodedClip


class AnimError(SinewyError):
    """A request the file cannot satisfy (unknown clip, no meshes, bad time)."""


def find_clip(clips: Asset | Sequence[Clip], selector: str | int | None, *,
              source: str = "") -> Clip:
    """A clip of ``clips`` (an asset's, or a list) by exact name, a unique part of its name
    (any case), or its index (an int or its digits); the first when ``None``. ``AnimError``
    names the clips when none or several match (``source``, a file name, starts the message)."""
    clips = clips.clips if isinstance(clips, Asset) else list(clips)
    names = [clip.name for clip in clips]
    where = f"{source}: " if source else ""
    if not names:
        raise AnimError(f"{where}there are no clips to choose from")
    if selector is None:
        return clips[0]
    if isinstance(selector, int) and not isinstance(selector, bool):
        selector = str(selector)
    if not isinstance(selector, str) or not selector.strip():
        raise AnimError(f"{where}clip {selector!r}: expected a clip name, a part of one, "
                        "or an index")
    exact = [i for i, name in enumerate(names) if name == selector]
    if len(exact) > 1:
        indices = ", ".join(map(str, exact[:-1])) + f" and {exact[-1]}"
        raise AnimError(f"{where}{selector!r} names clips {indices}: give the index")
    if exact:
        return clips[exact[0]]
    if selector.lstrip("-").isdigit():
        index = int(selector)
        if not 0 <= index < len(names):
            raise AnimError(f"{where}clip index {index} out of range (0..{len(names) - 1})")
        return clips[index]
    matches = [i for i, name in enumerate(names) if selector.lower() in name.lower()]
    if len(matches) == 1:
        return clips[matches[0]]
    listing = ", ".join(repr(n) for n in names)
    if not matches:
        raise AnimError(f"{where}no clip matches {selector!r} (clips: {listing})")
    raise AnimError(f"{where}{selector!r} matches several clips: "
                    + ", ".join(repr(names[i]) for i in matches))


_decoded: dict[int, DecodedClip] = {}


def decoded(clip: Clip) -> DecodedClip:
    """``clip`` decoded for sampling, once per process while the clip lives (shared, immutable)."""
    key = id(clip)
    found = _decoded.get(key)
    if found is None:
        found = _decoded[key] = DecodedClip.from_clip(clip)
        weakref.finalize(clip, _decoded.pop, key, None)
    return found
