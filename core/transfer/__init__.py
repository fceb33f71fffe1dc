"""Motion transfer: BVH joints → the avatar's rig, the avatar's rig → your character, timeline."""
