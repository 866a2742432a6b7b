(A short ARROW move for the end-to-end tests.)
G17 G21 G90 G94
G1 X3 Y1 F1200
G1 X0 Y0 Z1
M30
