%YAML:1.0
---
cameraMatrix1: !!opencv-matrix
   rows: 3
   cols: [ 3
   data: [ 500., 0., 320.
