#!/usr/bin/env python3
"""Mesh steps of make.sh, standard library only.

  meshtool.py spm2obj IN.spm OUT.obj        SuperTuxKart's static SPM mesh -> OBJ (positions, triangles)
  meshtool.py xform IN.obj OUT.obj [--yup|--lhyup] [--scale S] [--rotz DEG] [--move dx,dy,dz]
                    [--crop x0,y0,z0,x1,y1,z1] [--origin]
        --yup     y-up right-handed (assimp's output) to z-up: (x, y, z) -> (x, -z, y)
        --lhyup   y-up left-handed (SuperTuxKart, Irrlicht) to z-up: (x, y, z) -> (x, z, y)
        --scale   metres per unit, applied first
        --rotz    then a turn about z, degrees, and --move a shift, m
        --drop    MATERIAL@x0,y0,z0,x1,y1,z1: remove the triangles of that `usemtl` material
                  lying wholly in the box (after the moves; e.g. a closed door's leaf); repeatable
        --crop    keep the triangles whose bounding box meets this box (after --yup and --scale)
        --origin  move the result so that its bounding box starts at (0, 0, 0)
  meshtool.py merge OUT.obj IN.obj...       all triangles of the inputs in one file
  meshtool.py info IN.obj                   triangles and bounding box
  meshtool.py slice IN.obj Z [CELL]         a top view of the triangles crossing height Z

Writes only `v` and `f` lines (faces with more than three corners as fans), so that the
OBJ that hoverplan reads holds geometry and nothing else.
"""
import math
import struct
import sys


def read_obj(path, materials=None):
    """Vertices and triangles; `materials`, a list, gets each triangle's `usemtl` name."""
    vs, tris, mtl = [], [], ""
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("usemtl"):
                mtl = line.split(None, 1)[1].strip() if len(line.split()) > 1 else ""
            elif line.startswith("v "):
                p = line.split()
                vs.append((float(p[1]), float(p[2]), float(p[3])))
            elif line.startswith("f "):
                idx = []
                for tok in line.split()[1:]:
                    i = int(tok.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(vs) + i)
                for k in range(1, len(idx) - 1):
                    tris.append((idx[0], idx[k], idx[k + 1]))
                    if materials is not None:
                        materials.append(mtl)
    return vs, tris


def write_obj(path, vs, tris, comment):
    used = sorted({i for t in tris for i in t})
    new = {old: k + 1 for k, old in enumerate(used)}
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"# {comment}\n")
        for i in used:
            x, y, z = vs[i]
            f.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for a, b, c in tris:
            f.write(f"f {new[a]} {new[b]} {new[c]}\n")


def spm2obj(src, dst):
    """Static SPM ("SPMN") as SuperTuxKart 1.x writes it: header, texture names, then per
    material group its vertices (position, optional packed normal, colour, UVs, tangent) and
    16- or 8-bit indices."""
    data = open(src, "rb").read()
    pos = 0

    def take(n):
        nonlocal pos
        if pos + n > len(data):
            sys.exit(f"{src}: truncated at byte {pos}")
        b = data[pos:pos + n]
        pos += n
        return b

    if take(2) != b"SP":
        sys.exit(f"{src}: not an SPM file")
    byte = take(1)[0]
    if byte >> 3 != 1:
        sys.exit(f"{src}: SPM version {byte >> 3}, expected 1")
    kind = byte & ~0x08
    if kind != 2:
        sys.exit(f"{src}: only static SPM meshes are read (kind {kind})")
    flags = take(1)[0]
    normal, vcolor, tangent = flags & 1, flags >> 1 & 1, flags >> 2 & 1
    take(24)  # bounding box
    (n_tex,) = struct.unpack("<H", take(2))
    uv = []
    for _ in range(n_tex):
        t1 = take(take(1)[0])
        t2 = take(take(1)[0])
        uv.append((len(t1) > 0, len(t2) > 0))
    vs, tris = [], []
    (n_groups,) = struct.unpack("<H", take(2))
    for _ in range(n_groups):
        (n_mat,) = struct.unpack("<H", take(2))
        for _ in range(n_mat):
            nv, ni, mat = struct.unpack("<IIH", take(10))
            uv1, uv2 = uv[mat]
            base = len(vs)
            for _ in range(nv):
                vs.append(struct.unpack("<fff", take(12)))
                if normal:
                    take(4)
                if vcolor and take(1)[0] != 128:
                    take(3)
                if uv1:
                    take(4)
                    if uv2:
                        take(4)
                    if tangent:
                        take(4)
            if nv > 255:
                idx = struct.unpack(f"<{ni}H", take(2 * ni))
            else:
                idx = take(ni)
            for k in range(0, ni - 2, 3):
                tris.append((base + idx[k], base + idx[k + 1], base + idx[k + 2]))
    write_obj(dst, vs, tris, f"converted from {src}")
    print(f"{dst}: {len(tris)} triangles")


def xform(args):
    src, dst = args[0], args[1]
    yup, lhyup, scale, crop, origin, rotz, move = False, False, 1.0, None, False, 0.0, (0.0, 0.0, 0.0)
    drops = []
    i = 2
    while i < len(args):
        a = args[i]
        if a == "--yup":
            yup = True
        elif a == "--drop":
            i += 1
            name, box = args[i].rsplit("@", 1)
            drops.append((name, [float(x) for x in box.split(",")]))
        elif a == "--lhyup":
            lhyup = True
        elif a == "--rotz":
            i += 1
            rotz = float(args[i])
        elif a == "--move":
            i += 1
            move = tuple(float(x) for x in args[i].split(","))
        elif a == "--scale":
            i += 1
            scale = float(args[i])
        elif a == "--crop":
            i += 1
            crop = [float(x) for x in args[i].split(",")]
        elif a == "--origin":
            origin = True
        else:
            sys.exit(f"unknown option {a}")
        i += 1
    mats = []
    vs, tris = read_obj(src, mats)
    vs = [(x * scale, y * scale, z * scale) for x, y, z in vs]
    if yup:
        vs = [(x, -z, y) for x, y, z in vs]
    if lhyup:
        vs = [(x, z, y) for x, y, z in vs]
    c, sn = math.cos(math.radians(rotz)), math.sin(math.radians(rotz))
    vs = [(c * x - sn * y + move[0], sn * x + c * y + move[1], z + move[2]) for x, y, z in vs]
    for name, box in drops:
        before = len(tris)

        def inside(t):
            return all(box[k] <= vs[i][k] <= box[k + 3] for i in t for k in range(3))

        kept = [(t, m) for t, m in zip(tris, mats) if not (m == name and inside(t))]
        tris, mats = [t for t, _ in kept], [m for _, m in kept]
        if len(tris) == before:
            sys.exit(f"{src}: --drop {name}@{box} matches no triangle")
        print(f"--drop {name}@{box}: {before - len(tris)} triangles removed")
    if crop:
        lo, hi = crop[:3], crop[3:]

        def meets(t):
            return all(min(vs[i][k] for i in t) <= hi[k] and max(vs[i][k] for i in t) >= lo[k] for k in range(3))

        tris = [t for t in tris if meets(t)]
    if origin:
        used = {i for t in tris for i in t}
        m = [min(vs[i][k] for i in used) for k in range(3)]
        vs = [(x - m[0], y - m[1], z - m[2]) for x, y, z in vs]
    write_obj(dst, vs, tris, f"from {src}: yup {yup}, lhyup {lhyup}, scale {scale}, rotz {rotz}, move {move}, "
              f"crop {crop}, origin {origin}")
    info(dst)


def info(path):
    vs, tris = read_obj(path)
    used = {i for t in tris for i in t}
    lo = [min(vs[i][k] for i in used) for k in range(3)]
    hi = [max(vs[i][k] for i in used) for k in range(3)]
    print(f"{path}: {len(tris)} triangles, bounds {[round(v, 3) for v in lo]} .. {[round(v, 3) for v in hi]}")


def slice_(path, z, cell):
    vs, tris = read_obj(path)
    used = {i for t in tris for i in t}
    lo = [min(vs[i][k] for i in used) for k in range(2)]
    hi = [max(vs[i][k] for i in used) for k in range(2)]
    nx, ny = int((hi[0] - lo[0]) / cell) + 1, int((hi[1] - lo[1]) / cell) + 1
    grid = [[" "] * nx for _ in range(ny)]
    for t in tris:
        p = [vs[i] for i in t]
        zs = [q[2] for q in p]
        if not (min(zs) <= z <= max(zs)):
            continue
        # Mark the cells under the part of the triangle near height z (its edge crossings).
        pts = []
        for a in range(3):
            b = (a + 1) % 3
            za, zb = p[a][2], p[b][2]
            if za == zb:
                if abs(za - z) < 1e-9:
                    pts += [p[a], p[b]]
                continue
            s = (z - za) / (zb - za)
            if 0 <= s <= 1:
                pts.append(tuple(p[a][k] + s * (p[b][k] - p[a][k]) for k in range(3)))
        for a in range(len(pts)):
            for b in range(a + 1, len(pts)):
                n = int(max(abs(pts[a][0] - pts[b][0]), abs(pts[a][1] - pts[b][1])) / cell * 2) + 1
                for s in range(n + 1):
                    x = pts[a][0] + (pts[b][0] - pts[a][0]) * s / n
                    y = pts[a][1] + (pts[b][1] - pts[a][1]) * s / n
                    grid[int((y - lo[1]) / cell)][int((x - lo[0]) / cell)] = "#"
    print(f"z = {z}, x from {lo[0]:.2f}, y from {lo[1]:.2f} (top row = max y), cell {cell} m")
    for j in reversed(range(ny)):
        print(f"{lo[1] + j * cell:8.2f} " + "".join(grid[j]))


if __name__ == "__main__":
    cmd, rest = sys.argv[1], sys.argv[2:]
    if cmd == "spm2obj":
        spm2obj(rest[0], rest[1])
    elif cmd == "xform":
        xform(rest)
    elif cmd == "merge":
        vs, tris = [], []
        for src in rest[1:]:
            v, t = read_obj(src)
            tris += [(a + len(vs), b + len(vs), c + len(vs)) for a, b, c in t]
            vs += v
        write_obj(rest[0], vs, tris, "merged from " + ", ".join(rest[1:]))
        info(rest[0])
    elif cmd == "info":
        info(rest[0])
    elif cmd == "slice":
        slice_(rest[0], float(rest[1]), float(rest[2]) if len(rest) > 2 else 0.5)
    else:
        sys.exit(__doc__)
