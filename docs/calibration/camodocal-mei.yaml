%YAML:1.0
---
model_type: MEI
camera_name: camera
image_width: 752
image_height: 480
mirror_parameters:
   xi: 1.7
distortion_parameters:
   k1: -0.15
   k2: 0.02
   p1: 1.0e-03
   p2: -5.0e-04
projection_parameters:
   gamma1: 1100.5
   gamma2: 1101.2
   u0: 376.1
   v0: 240.3
