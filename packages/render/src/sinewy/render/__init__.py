"""sinewy render: moderngl drawing in a glfw window or headless EGL, cameras, sprites, capture.

Modules: ``plugin`` (``RenderPlugin``, ``RenderSettings``), ``camera`` (``Camera2D``,
``Camera3D``, ``spawn_camera``), ``transform`` (``Transform``, ``Transforms``), ``graphics``
(``GameObject``, ``GraphicsObject``, ``DirectionalLight``), ``model`` (``Model``), ``material``
(``Material``, ``Texture``), ``shader`` (``Shader``), ``sprites`` (``Sprite``, ``SpriteSheet``,
``Sprites``), ``capture`` (``Recorder``, ``save_png``, ``save_gif``), ``context``
(``RenderContext``), ``system`` (``Renderer``). Import what you use from its module; this package
module imports nothing. The version is the distribution's (``sinewy plugins`` shows it).
"""
