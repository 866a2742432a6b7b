(A short SPIDER4 cut for the end-to-end tests: plunge 1 mm into the stock, a line and an arc.)
G17 G21 G90 G94
M3 S7000
G1 Z-1 F600
G1 X6 F1200
G3 X6 Y6 I0 J3
G1 X0 Y0
G0 Z2
M5
M30
