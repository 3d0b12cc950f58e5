%YAML:1.0
---
image_width: 4000
image_height: 3000
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 3680.6233704073338, 0., 2102.6625405688546, 0.,
       3656.2617103447137, 1564.6977348163109, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0.20675137475856414, -0.0096118308878936354,
       -0.00041070887819177307, -5.5632963604997348e-05,
       0.041464141722499764 ]
