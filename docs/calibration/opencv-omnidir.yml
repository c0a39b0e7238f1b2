%YAML:1.0
---
calibration_time: "Tue Dec 15 06:00:00 2026"
nFrames: 24
image_width: 1280
image_height: 960
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 345.2, 0., 641.1, 0., 344.9, 478.3, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ -0.281, 0.071, 6.0e-04, -3.0e-04 ]
xi: !!opencv-matrix
   rows: 1
   cols: 1
   dt: d
   data: [ 0.92 ]
rms: 0.31
