%YAML:1.0
---
imageSize: [ 752, 480 ]
# MYNT EYE S (wide angle, 752x480 grey), factory calibration from the camera's
# factory parameter file (小觅相机参数.txt) (shared/data/evision_mynteye_s_raw). Authored by Parallax.
# The factory "Extrinsics right to left" are used as-is as OpenCV (R, T), i.e.
# x_right = R x_left + T, which is what rectifies these images (median SIFT |dy|
# 0.4-0.7 px); T is converted from millimetres to metres.
cameraMatrix1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 359.53540708423275873, 0., 375.20924285484744587,
       0., 360.66307482249675331, 241.28155681229438301,
       0., 0., 1. ]
distCoeffs1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.27325783486024036, 0.05839269546925033, -0.00063147476946172,
       -0.00078944284175937, 0. ]
cameraMatrix2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 363.61112395441432454, 0., 360.90385993307830859,
       0., 363.81186815047794880, 242.03655046527234163,
       0., 0., 1. ]
distCoeffs2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.30777940482497357, 0.08601316053877246, -0.00038514931477825,
       -0.00007709156114081, 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 1.0e10, 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.12053692550716567666, 0.00020663185043340576, 0.00150931374558159193 ]
