header:
  seq: 1043
  stamp:
    secs: 1712345678
    nsecs: 123456789
  frame_id: "camera_optical_frame"
height: 1080
width: 1920
distortion_model: "plumb_bob"
D: [-0.041, 0.012, 0.0, 0.0, 0.0]
K: [1400.5, 0.0, 960.25, 0.0, 1401.75, 540.5, 0.0, 0.0, 1.0]
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [1400.5, 0.0, 960.25, 0.0, 0.0, 1401.75, 540.5, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
binning_y: 0
roi:
  x_offset: 0
  y_offset: 0
  height: 0
  width: 0
  do_rectify: False
---
