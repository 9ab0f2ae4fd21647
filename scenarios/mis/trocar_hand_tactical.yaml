# Issue 17: as trocar_tactical.yaml, but the marker is hidden by the surgeon's other hand passing
# in front of it in models/mis.xml (sim/mis_scene.hpp), not by a scheduled window: the OTS loses
# the marker where fewer than three spheres are in line of sight from both lenses.
#   otsimu trocar scenarios/mis/trocar_hand_tactical.yaml --out out/trocar-hand
include: trocar_tactical.yaml
occluder: hand
