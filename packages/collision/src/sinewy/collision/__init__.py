"""sinewy collision: tight bounding spheres, a sphere hierarchy along the entity tree, one
vectorised broadphase, layers and masks, enter / stay / exit events, ray casts and a debug draw;
static triangle meshes with a BVH, batched ray / sphere / capsule casts, closest points and
contacts against them, and a kinematic capsule character controller.

The public names are exported here and imported on first use (``from sinewy.collision import
Collider``); the plugin class is ``CollisionPlugin``. The version is the distribution's
(``sinewy plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "colliders": ["Collider", "ColliderError", "CollisionEnter", "CollisionExit",
                  "CollisionStay", "Collisions"],
    "controller": ["CharacterControllers"],
    "mesh": ["Contacts", "MeshError", "MeshHits", "TriangleMesh"],
    "world": ["BoxCollider", "CapsuleCollider", "MeshCollider", "MeshColliders", "WorldHits"],
    "debug": ["CollisionDebug"],
    "plugin": ["CollisionPlugin"],
    "raycast": ["RayHit", "RayHits"],
    "sphere": ["SphereError", "bounding_sphere"],
})
