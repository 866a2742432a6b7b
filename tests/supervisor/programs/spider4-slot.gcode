(A straight full-width slot along +x for the milling evidence test: 0.5 mm deep in aluminium,)
(300 mm/min, 12000 rpm, so that the average cutting force is Altintas's slotting closed form.)
G17 G21 G90 G94
M3 S12000
G1 Z-0.5 F60
G1 X20 F300
G0 Z2
M5
M30
