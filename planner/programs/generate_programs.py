#!/usr/bin/env python3
"""Writes the shipped sample programs (run from this folder; the .gcode files are committed).

arrow-pyramid.gcode      ARROW, Saied et al. sec. 5.1: a squared pyramid milled from a cube.
spider4-free-motion.gcode SPIDER4 case study 1 (Fig. 5): free motion at F2400, spindle off.
spider4-milling.gcode     SPIDER4 case study 2 (Fig. 6-7): a 1 in styrofoam plate, 5 mm cutting depth,
                          S7000, cutting (G1/G2/G3 at Z-5) and non-cutting (G0 at Z5) moves, F1200
                          (run at 2400 / 24000 mm/min with the planner's feed override x2 / x20).
spider4-milling-paper.gcode the same part with two pockets more: the paper's task length.
Program frame: X, Y in the workpiece plane, Z up, origin at the top of the stock, mm.
"""
import math


def fmt(v):
    s = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def pyramid():
    cube = 80.0       # stock: 80 mm cube, top at Z0
    height = 40.0     # pyramid: 80 x 80 base at Z-40, apex at Z0, 45 degree faces
    tool_r = 5.0      # 10 mm end mill; the program is the tool-centre path
    layer = 5.0
    step = 8.0
    out = ["%", "(ARROW: squared pyramid milled from an 80 mm cube, Saied et al. sec. 5.1)",
           "(tool-centre path of a 10 mm end mill; square rings at 5 mm layers, 8 mm step-over)",
           "G17 G21 G90 G94", "M3 S12000", "G0 Z10"]
    outer = cube / 2 + tool_r
    z = -layer
    while z >= -height - 1e-9:
        inner = -z + tool_r  # half-width of the pyramid at this depth, plus the tool radius
        rings = []
        hw = outer
        while hw > inner + 1e-9:
            rings.append(hw)
            hw -= step
        rings.append(inner)
        out.append(f"(layer Z{fmt(z)})")
        out.append(f"G0 X{fmt(-rings[0])} Y{fmt(-rings[0])}")
        out.append(f"G1 Z{fmt(z)} F600")
        out.append("F2400")
        for k, hw in enumerate(rings):
            if k > 0:
                out.append(f"G1 X{fmt(-hw)} Y{fmt(-hw)}")
            out += [f"G1 X{fmt(hw)} Y{fmt(-hw)}", f"Y{fmt(hw)}", f"X{fmt(-hw)}", f"Y{fmt(-hw)}"]
        out.append("G0 Z10")
        z -= layer
    out += ["G0 X0 Y0", "M5", "M30", "%"]
    return out


def free_motion():
    out = ["%", "(SPIDER4 case study 1: free-motion trajectory, spindle off, F2400)",
           "G17 G21 G90 G94", "M5", "G0 X-100 Y-60 Z0", "G1 X60 Y-60 F2400",
           "G3 X100 Y-20 I0 J40", "G1 Y20", "G3 X60 Y60 I-40 J0", "G1 X-60",
           "G3 X-100 Y20 I0 J-40", "G1 Y-20", "G3 X-60 Y-60 I40 J0",
           "(helix down around the centre)", "G1 X0 Y-60", "G3 X0 Y-60 I0 J60 Z-30",
           "(a half circle in the ZX plane and one in the YZ plane)", "G18 G2 X0 Y-60 Z30 I0 K30",
           "G19 G3 Y0 Z30 J30 K0", "G17",
           "(a polyline through 3-D points, smoothed by the spline)"]
    for k in range(1, 41):
        a = k * math.pi / 20
        out.append(f"G1 X{fmt(60 * math.sin(a))} Y{fmt(40 * math.sin(2 * a))} Z{fmt(30 - 15 * (1 - math.cos(a)))}")
    out += ["G0 X0 Y0 Z0", "M30", "%"]
    return out


DEPTH = -5.0  # SPIDER4 case study 2: 5 mm cutting depth
SAFE = 5.0


def milling_header(title):
    return ["%", title, "(cutting moves: G1/G2/G3 at Z-5; non-cutting moves: G0 at Z5)",
            "G17 G21 G90 G94", "M3 S7000", "G0 Z5"]


def milling_footer():
    return ["G0 X0 Y0", "M5", "M30", "%"]


def milling():
    return (milling_header("(SPIDER4 case study 2: milling a 1 in styrofoam plate, cutting depth 5 mm, S7000)")
            + milling_features() + milling_footer())


def rectangular_pocket(cx, cy, width, height, step, corner=4.0):
    """Cleared contour-parallel from the inside out (tool-centre path): rounded-rectangle rings
    `step` apart, each tangent-continuous (G1 sides, G3 corners of radius `corner`) so the feed
    holds around it; the outermost ring is the pocket's wall."""
    rings = []
    hw, hh = width / 2, height / 2
    while hh >= corner and hw >= corner:
        rings.append((hw, hh))
        hw, hh = hw - step, hh - step
    rings.reverse()
    out = [f"G0 X{fmt(cx)} Y{fmt(cy - rings[0][1])}", f"G1 Z{fmt(DEPTH)}"]
    for k, (hw, hh) in enumerate(rings):
        r = corner
        if k > 0:
            out.append(f"G1 X{fmt(cx)} Y{fmt(cy - hh)}")
        out += [f"G1 X{fmt(cx + hw - r)} Y{fmt(cy - hh)}", f"G3 X{fmt(cx + hw)} Y{fmt(cy - hh + r)} I0 J{fmt(r)}",
                f"G1 X{fmt(cx + hw)} Y{fmt(cy + hh - r)}", f"G3 X{fmt(cx + hw - r)} Y{fmt(cy + hh)} I{fmt(-r)} J0",
                f"G1 X{fmt(cx - hw + r)} Y{fmt(cy + hh)}", f"G3 X{fmt(cx - hw)} Y{fmt(cy + hh - r)} I0 J{fmt(-r)}",
                f"G1 X{fmt(cx - hw)} Y{fmt(cy - hh + r)}", f"G3 X{fmt(cx - hw + r)} Y{fmt(cy - hh)} I{fmt(r)} J0",
                f"G1 X{fmt(cx)} Y{fmt(cy - hh)}"]
    out.append(f"G0 Z{fmt(SAFE)}")
    return out


def milling_paper():
    """Case study 2's part at the paper's task length (about 154 s at F1200 and 69 s at F2400,
    sec. V-F): the features of spider4-milling.gcode and three pockets in the free parts of the
    plate. The paper's two times are not one path at two feeds (154 s x 1200 / 2400 = 77 s, more
    than 69 s, before any time that does not scale with the feed), so the cutting length is
    chosen to miss both by about the same share (8 %)."""
    return (milling_header("(SPIDER4 case study 2 at the paper's task length: a 1 in styrofoam plate, 5 mm deep, S7000)")
            + milling_features()
            + ["(pocket below the circular one)"] + rectangular_pocket(-59, -38, 62, 26, POCKET_STEP)
            + ["(pocket above the circular one)"] + rectangular_pocket(-54, 39, 72, 26, POCKET_STEP)
            + ["(pocket right of the slot)"] + rectangular_pocket(65, -24, 20, 36, POCKET_STEP)
            + milling_footer())


POCKET_STEP = 3.0  # ring spacing of the pockets (mm): a 6 mm end mill, half its width


def milling_features():
    depth, safe = DEPTH, SAFE
    out = []
    # Outer contour: 200 x 120 plate, R15 corners on the left, a 30 degree chamfer on the right.
    out += [f"G0 X-85 Y-60", f"G1 Z{fmt(depth)} F1200",
            "G1 X70 Y-60",
            f"G1 X100 Y{fmt(-60 + 30 * math.tan(math.radians(60)))}",
            "G1 X100 Y60", "G1 X-85 Y60", "G3 X-100 Y45 I0 J-15", "G1 Y-45", "G3 X-85 Y-60 I15 J0",
            f"G0 Z{fmt(safe)}"]
    # Circular pocket, 40 mm diameter, spiralled from the centre.
    out += ["G0 X-50 Y0", f"G1 Z{fmt(depth)}"]
    for r in (5, 10, 15):
        out += [f"G1 X{fmt(-50 + r)} Y0", f"G3 X{fmt(-50 + r)} Y0 I{fmt(-r)} J0"]
    out += [f"G0 Z{fmt(safe)}"]
    # A slot with round ends.
    out += ["G0 X-10 Y-30", f"G1 Z{fmt(depth)}", "G1 X40 Y-30", "G3 X40 Y-10 I0 J10", "G1 X-10 Y-10",
            "G3 X-10 Y-30 I0 J-10", f"G0 Z{fmt(safe)}"]
    # An engraved zig-zag (dimensions in degrees: 60 degree flanks), then the letter-like S curve.
    out += ["G0 X0 Y20", f"G1 Z{fmt(depth)}"]
    x = 0.0
    for k in range(6):
        x += 10.0
        out.append(f"G1 X{fmt(x)} Y{fmt(20 + (17.3205 if k % 2 == 0 else 0))}")
    out += [f"G0 Z{fmt(safe)}", "G0 X70 Y10", f"G1 Z{fmt(depth)}", "G2 X70 Y30 I0 J10", "G3 X70 Y50 I0 J10",
            f"G0 Z{fmt(safe)}"]
    return out


for name, lines in (("arrow-pyramid.gcode", pyramid()), ("spider4-free-motion.gcode", free_motion()),
                    ("spider4-milling.gcode", milling()), ("spider4-milling-paper.gcode", milling_paper())):
    with open(name, "w") as f:
        f.write("\n".join(lines) + "\n")
