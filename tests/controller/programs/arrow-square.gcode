%
(controller node tests, ARROW: a 15 mm square at 3 m/min that starts moving at once)
G17 G21 G90 G94
G1 X15 Y0 Z0 F3000
G1 X15 Y15
G1 X0 Y15
G1 X0 Y0
%
