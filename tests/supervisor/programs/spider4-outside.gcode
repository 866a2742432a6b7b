(A program that leaves SPIDER4's workspace on line 5: the run must be refused before it starts.)
G17 G21 G90 G94
M3 S7000
G1 X5 F600
G1 X900
M5
M30
