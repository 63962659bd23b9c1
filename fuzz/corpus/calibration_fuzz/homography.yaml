%YAML:1.0
---
camera_to_projector: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.0101010101010102e+00, 2.0e-02, -3.5e+01, -1.0e-02,
       9.8e-01, 1.2e+01, 1.0e-05, -2.0e-05, 1. ]
