"""sinewy-render: moderngl drawing in a glfw window or headless EGL, cameras, sprites, capture."""

from sinewy.render.camera import Camera2D, Camera3D, spawn_camera
from sinewy.render.capture import Recorder, load_png, save_gif, save_png
from sinewy.render.context import RenderContext, RenderContextError
from sinewy.render.graphics import DirectionalLight, GameObject, GraphicsObject
from sinewy.render.material import Material, Texture, TextureError
from sinewy.render.model import Model, ModelError
from sinewy.render.plugin import RenderPlugin, RenderSettings
from sinewy.render.shader import Shader, ShaderError
from sinewy.render.sprites import Sprite, Sprites, SpriteSheet
from sinewy.render.system import Renderer
from sinewy.render.transform import Transform, TransformError, Transforms

__all__ = [
    "Camera2D",
    "Camera3D",
    "DirectionalLight",
    "GameObject",
    "GraphicsObject",
    "Material",
    "Model",
    "ModelError",
    "Recorder",
    "RenderContext",
    "RenderContextError",
    "RenderPlugin",
    "RenderSettings",
    "Renderer",
    "Shader",
    "ShaderError",
    "Sprite",
    "SpriteSheet",
    "Sprites",
    "Texture",
    "TextureError",
    "Transform",
    "TransformError",
    "Transforms",
    "load_png",
    "save_gif",
    "save_png",
    "spawn_camera",
]
