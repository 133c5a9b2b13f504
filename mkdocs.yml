site_name: sinewy
site_description: A Python game engine for skinned, animated 3D and crisp 2D games
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  links:
    absolute_links: relative_to_docs
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [packages/core/src, packages/render/src, packages/input/src, packages/anim/src,
                  packages/collision/src, packages/fonts/src, packages/audio/src,
                  packages/offline/src, packages/fbx/src, packages/gltf/src, packages/profile/src]
          options: {show_source: false, docstring_style: sphinx, show_root_heading: true,
                    members_order: source, show_if_no_docstring: false}
nav:
  - Home: index.md
  - Tutorials:
      - A first 2D game: tutorials/first-2d-game.md
      - A first 3D scene: tutorials/first-3d-scene.md
      - Converting assets: tutorials/converting-assets.md
      - Writing a plugin: tutorials/writing-a-plugin.md
      - Testing a game headless: tutorials/testing-headless.md
  - How-to:
      - Sounds and music: howto/sound.md
      - Input maps and scripted input: howto/input-maps.md
      - Screens with states: howto/states.md
      - Collisions and a walking capsule: howto/collision.md
      - Text on screen: howto/text.md
      - The viewer: howto/viewer.md
  - Explanation:
      - Architecture: architecture.md
      - The App: app.md
      - The .snw format: format.md
      - Allocator: alloc.md
      - Maths: math.md
      - Rendering: render.md
      - Animation: anim.md
      - Offline pipeline: offline.md
      - FBX conversion: fbx.md
      - glTF import: gltf.md
      - Input: input.md
      - Collision: collision.md
      - Fonts: fonts.md
      - Audio: audio.md
      - Games: games.md
  - Reference:
      - sinewy-core: reference/core.md
      - sinewy-render: reference/render.md
      - sinewy-input: reference/input.md
      - sinewy-anim: reference/anim.md
      - sinewy-collision: reference/collision.md
      - sinewy-fonts: reference/fonts.md
      - sinewy-audio: reference/audio.md
      - sinewy-offline: reference/offline.md
      - sinewy-fbx: reference/fbx.md
      - sinewy-gltf: reference/gltf.md
      - sinewy-profile: reference/profile.md
