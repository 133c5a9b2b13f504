"""sinewy render: moderngl drawing in a glfw window or headless EGL, cameras, sprites, capture.

The public names are exported here and imported on first use (``from sinewy.render import
Camera3D``); the plugin class is ``RenderPlugin``. The version is the distribution's (``sinewy
plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "assets": ["AssetServer", "LoadedAsset"],
    "camera": ["Camera2D", "Camera3D", "spawn_camera"],
    "capture": ["Recorder", "load_png", "save_gif", "save_png"],
    "context": ["RenderContext", "RenderContextError"],
    "graphics": ["DirectionalLight", "GameObject", "GraphicsObject"],
    "lights": ["PointLight", "Sky", "SpotLight", "SunLight", "spawn_light"],
    "material": ["Material", "Texture", "TextureError"],
    "model": ["Model", "ModelError"],
    "pbr": ["PbrMaterial"],
    "plugin": ["RenderPlugin", "RenderSettings"],
    "shader": ["ComputeShader", "Shader", "ShaderError"],
    "spawn": ["AssetInstance", "SpawnError", "spawn_asset"],
    "sprites": ["Sprite", "SpriteSheet", "Sprites"],
    "submesh": ["MeshData", "Submesh", "VertexSlot"],
    "system": ["Renderer"],
    "transform": ["Transform", "TransformError", "Transforms"],
})
