# Kalibr camchain (kalibr_calibrate_cameras --models omni-radtan): one omnidirectional camera.
cam0:
  cam_overlaps: []
  camera_model: omni
  distortion_coeffs: [-0.0231, 0.0054, 0.0011, -0.0004]
  distortion_model: radtan
  intrinsics: [1.1421, 803.2, 802.7, 320.4, 241.8]
  resolution: [640, 480]
  rostopic: /cam0/image_raw
