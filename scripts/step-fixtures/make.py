"""Write the STEP test models of tests/fixtures/step/ and their reference data.

Run at development time only (the tests read the files this writes and need
no Python):

    python3 scripts/step-fixtures/make.py tests/fixtures/step

Needs OpenCASCADE's Python package (`pip install cadquery-ocp-novtk`, module
`OCP`). Each model is built with OpenCASCADE's modelling algorithms and
written by its STEP writer (AP214, millimetres):

* `filleted_box.step`: a 40 x 30 x 20 box, every edge filleted with radius
  4 (BRepFilletAPI_MakeFillet): 6 planes, 12 cylinders, 8 spheres.
* `holed_part.step`: a 60 x 40 x 10 plate cut by two through holes
  (BRepAlgoAPI_Cut), its top outer edges chamfered 2 mm and one hole's top
  edge chamfered 1.5 mm (BRepFilletAPI_MakeChamfer): planes, cylinders, a
  cone.
* `loft.step`: a solid lofted (BRepOffsetAPI_ThruSections, smooth) through
  three closed B-spline sections: a B-spline side and two planar caps.
* `revolved.step`: a B-spline profile revolved by 270 degrees
  (BRepPrimAPI_MakeRevol) and a B-spline curve extruded
  (BRepPrimAPI_MakePrism), fused into one compound of two solids: surfaces of
  revolution and of linear extrusion.
* `assembly.step`: a two-part assembly through XCAF (STEPCAFControl_Writer,
  names and colours): a red base plate and a blue post (a cylinder whose top
  edge is filleted: a torus), the post placed twice on the plate.

A larger model for timing the converter, not checked in (1.4 MB):

    python3 scripts/step-fixtures/make.py --grid-plate /tmp/grid_plate.step

writes `grid_plate.step`: a 240 x 240 x 12 plate cut by a 12 x 12 grid of
through holes (radius 6) in one BRepAlgoAPI_Cut, every hole's top and
bottom rim filleted with radius 1.5: 2 planes, 144 cylinders, 288 tori
and 4 side planes, 438 faces.

Beside each model, `NAME.json` holds OpenCASCADE's view of it, the
independent reference of the Rust tests: the bounding box; per face its
surface type and defining data (plane, cylinder, cone, sphere, torus) and
points sampled inside the face with their (u, v) in the surface's own
parametrisation (as the STEP file has it); and rays with every hit OCC's
IntCurvesFace_ShapeIntersector finds (parameter t along a unit direction).
Coordinates are in the file's unit (mm), in the assembly's world placement.
"""

import json
import math
import random
import sys
from pathlib import Path

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import (BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace,
                                BRepBuilderAPI_MakeWire, BRepBuilderAPI_Transform)
from OCP.BRepFilletAPI import BRepFilletAPI_MakeChamfer, BRepFilletAPI_MakeFillet
from OCP.BRepGProp import BRepGProp
from OCP.BRepOffsetAPI import BRepOffsetAPI_ThruSections
from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder,
                             BRepPrimAPI_MakePrism, BRepPrimAPI_MakeRevol)
from OCP.BRepTools import BRepTools
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.Bnd import Bnd_Box
from OCP.GeomAbs import (GeomAbs_Cone, GeomAbs_Cylinder, GeomAbs_Plane, GeomAbs_Sphere,
                         GeomAbs_Torus)
from OCP.GeomAPI import GeomAPI_Interpolate, GeomAPI_PointsToBSpline
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_RetDone
from OCP.IntCurvesFace import IntCurvesFace_ShapeIntersector
from OCP.Interface import Interface_Static
from OCP.Quantity import Quantity_Color, Quantity_TOC_RGB
from OCP.STEPCAFControl import STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.collections import Array1_gp_Pnt, HArray1_gp_Pnt
from OCP.TCollection import TCollection_ExtendedString
from OCP.TDataStd import TDataStd_Name
from OCP.TDocStd import TDocStd_Document
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Compound
from OCP.BRep import BRep_Builder
from OCP.XCAFDoc import XCAFDoc_ColorSurf, XCAFDoc_DocumentTool
from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Lin, gp_Pnt, gp_Pnt2d, gp_Trsf, gp_Vec


def faces(shape):
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        yield TopoDS.Face(ex.Current())
        ex.Next()


def edges(shape):
    ex = TopExp_Explorer(shape, TopAbs_EDGE)
    while ex.More():
        yield TopoDS.Edge(ex.Current())
        ex.Next()


def bounds(shape):
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    return xyz(box.CornerMin()) + xyz(box.CornerMax())


def xyz(p):
    return [p.X(), p.Y(), p.Z()]


def filleted_box():
    box = BRepPrimAPI_MakeBox(40.0, 30.0, 20.0).Shape()
    f = BRepFilletAPI_MakeFillet(box)
    for e in edges(box):
        f.Add(4.0, e)
    return f.Shape()


def holed_part():
    plate = BRepPrimAPI_MakeBox(60.0, 40.0, 10.0).Shape()
    for (x, y, r) in [(15.0, 20.0, 6.0), (42.0, 18.0, 8.0)]:
        hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(x, y, -1.0), gp_Dir(0, 0, 1)), r, 12.0).Shape()
        plate = BRepAlgoAPI_Cut(plate, hole).Shape()
    ch = BRepFilletAPI_MakeChamfer(plate)
    for e in edges(plate):
        x0, y0, z0, x1, y1, z1 = bounds(e)
        top = z0 > 9.9 and z1 > 9.9
        # Top outer edges: straight, on the boundary of the plate.
        outer = (x1 - x0 > 50 or y1 - y0 > 30)
        # The big hole's top rim: around (42, 18).
        rim = abs(0.5 * (x0 + x1) - 42.0) < 1.0 and abs(0.5 * (y0 + y1) - 18.0) < 1.0 and x1 - x0 > 15
        if top and outer:
            ch.Add(2.0, e)
        elif top and rim:
            ch.Add(1.5, e)
    return ch.Shape()


def grid_plate(n=12):
    plate = BRepPrimAPI_MakeBox(gp_Pnt(-120, -120, 0), 240.0, 240.0, 12.0).Shape()
    holes = TopoDS_Compound()
    bb = BRep_Builder()
    bb.MakeCompound(holes)
    pitch = 240.0 / n
    for i in range(n):
        for j in range(n):
            x, y = -120 + pitch * (i + 0.5), -120 + pitch * (j + 0.5)
            bb.Add(holes, BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(x, y, -1.0), gp_Dir(0, 0, 1)), 6.0, 14.0).Shape())
    plate = BRepAlgoAPI_Cut(plate, holes).Shape()
    f = BRepFilletAPI_MakeFillet(plate)
    for e in edges(plate):
        x0, y0, z0, x1, y1, z1 = bounds(e)
        # The holes' rims: circles of radius 6, at the top or the bottom.
        if x1 - x0 < 13 and y1 - y0 < 13 and abs(z1 - z0) < 1e-6:
            f.Add(1.5, e)
    return f.Shape()


def bspline_section(z, rx, ry, dx, wobble):
    # A smooth closed section: a periodic cubic interpolating 12 points.
    pts = HArray1_gp_Pnt(1, 12)
    for k in range(12):
        a = 2 * math.pi * k / 12
        r = 1.0 + wobble * math.cos(3 * a)
        pts.SetValue(k + 1, gp_Pnt(dx + rx * r * math.cos(a), ry * r * math.sin(a), z))
    interp = GeomAPI_Interpolate(pts, True, 1e-9)
    interp.Perform()
    edge = BRepBuilderAPI_MakeEdge(interp.Curve()).Edge()
    return BRepBuilderAPI_MakeWire(edge).Wire()


def loft():
    ts = BRepOffsetAPI_ThruSections(True, False)
    ts.AddWire(bspline_section(0.0, 20.0, 14.0, 0.0, 0.1))
    ts.AddWire(bspline_section(18.0, 12.0, 10.0, 4.0, 0.2))
    ts.AddWire(bspline_section(36.0, 16.0, 9.0, -2.0, 0.05))
    ts.Build()
    return ts.Shape()


def spline_edge(points):
    pts = Array1_gp_Pnt(1, len(points))
    for k, p in enumerate(points):
        pts.SetValue(k + 1, gp_Pnt(*p))
    curve = GeomAPI_PointsToBSpline(pts, 3, 3).Curve()
    return BRepBuilderAPI_MakeEdge(curve).Edge()


def revolved():
    # A closed profile in the xz plane: a spline bulge and two straight edges.
    a, b = (6.0, 0.0, 0.0), (6.0, 0.0, 20.0)
    bulge = spline_edge([a, (12.0, 0.0, 5.0), (9.0, 0.0, 12.0), (13.0, 0.0, 17.0), b])
    wire = BRepBuilderAPI_MakeWire(bulge, BRepBuilderAPI_MakeEdge(gp_Pnt(*b), gp_Pnt(*a)).Edge()).Wire()
    face = BRepBuilderAPI_MakeFace(wire, True).Face()
    rev = BRepPrimAPI_MakeRevol(face, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), math.radians(270)).Shape()
    # A spline-sided prism beside it.
    c0, c1 = (30.0, -5.0, 0.0), (30.0, 5.0, 0.0)
    wave = spline_edge([c0, (36.0, -3.0, 0.0), (33.0, 0.0, 0.0), (38.0, 3.0, 0.0), c1])
    w2 = BRepBuilderAPI_MakeWire(wave, BRepBuilderAPI_MakeEdge(gp_Pnt(*c1), gp_Pnt(*c0)).Edge()).Wire()
    f2 = BRepBuilderAPI_MakeFace(w2, True).Face()
    prism = BRepPrimAPI_MakePrism(f2, gp_Vec(0, 0, 15)).Shape()
    comp = TopoDS_Compound()
    bb = BRep_Builder()
    bb.MakeCompound(comp)
    bb.Add(comp, rev)
    bb.Add(comp, prism)
    return comp


def post():
    cyl = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 5.0, 25.0).Shape()
    f = BRepFilletAPI_MakeFillet(cyl)
    for e in edges(cyl):
        if bounds(e)[2] > 24.9:
            f.Add(2.0, e)
    return f.Shape()


def write_step(shape, path):
    Interface_Static.SetCVal_s("write.step.schema", "AP214")
    w = STEPControl_Writer()
    w.Transfer(shape, STEPControl_AsIs)
    assert w.Write(str(path)) == IFSelect_RetDone


def write_assembly(path):
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    st = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    ct = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    asm = st.NewShape()
    TDataStd_Name.Set_s(asm, TCollection_ExtendedString("assembly"))
    plate = st.AddShape(BRepPrimAPI_MakeBox(gp_Pnt(-20, -15, -6), 40.0, 30.0, 6.0).Shape(), False)
    TDataStd_Name.Set_s(plate, TCollection_ExtendedString("plate"))
    ct.SetColor(plate, Quantity_Color(0.8, 0.15, 0.1, Quantity_TOC_RGB), XCAFDoc_ColorSurf)
    part = st.AddShape(post(), False)
    TDataStd_Name.Set_s(part, TCollection_ExtendedString("post"))
    ct.SetColor(part, Quantity_Color(0.1, 0.3, 0.85, Quantity_TOC_RGB), XCAFDoc_ColorSurf)
    st.AddComponent(asm, plate, TopLoc_Location(gp_Trsf()))
    for (x, y, turn) in [(-10.0, 0.0, 0.0), (11.0, 3.0, 0.7)]:
        t = gp_Trsf()
        t.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), turn)
        m = gp_Trsf()
        m.SetTranslation(gp_Vec(x, y, 0.0))
        st.AddComponent(asm, part, TopLoc_Location(m.Multiplied(t)))
    st.UpdateAssemblies()
    Interface_Static.SetCVal_s("write.step.schema", "AP214")
    w = STEPCAFControl_Writer()
    w.SetColorMode(True)
    w.SetNameMode(True)
    w.Transfer(doc, STEPControl_AsIs)
    assert w.Write(str(path)) == IFSelect_RetDone


def surface_info(face):
    s = BRepAdaptor_Surface(face, True)
    t = s.GetType()
    if t == GeomAbs_Plane:
        p = s.Plane()
        return {"type": "plane", "origin": xyz(p.Location()), "normal": xyz(p.Axis().Direction())}
    if t == GeomAbs_Cylinder:
        c = s.Cylinder()
        return {"type": "cylinder", "origin": xyz(c.Location()), "axis": xyz(c.Axis().Direction()),
                "radius": c.Radius()}
    if t == GeomAbs_Cone:
        c = s.Cone()
        return {"type": "cone", "apex": xyz(c.Apex()), "axis": xyz(c.Axis().Direction()),
                "semi_angle": c.SemiAngle()}
    if t == GeomAbs_Sphere:
        c = s.Sphere()
        return {"type": "sphere", "center": xyz(c.Location()), "radius": c.Radius()}
    if t == GeomAbs_Torus:
        c = s.Torus()
        return {"type": "torus", "center": xyz(c.Location()), "axis": xyz(c.Axis().Direction()),
                "major": c.MajorRadius(), "minor": c.MinorRadius()}
    return {"type": "other"}


def reference(shape, rng):
    b = bounds(shape)
    lo, hi = b[:3], b[3:]
    out = {"min": list(lo), "max": list(hi), "faces": [], "rays": []}
    for face in faces(shape):
        info = surface_info(face)
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        surf = BRep_Tool.Surface_s(face)
        samples = []
        for _ in range(400):
            if len(samples) >= 12:
                break
            u, v = rng.uniform(u0, u1), rng.uniform(v0, v1)
            if BRepClass_FaceClassifier(face, gp_Pnt2d(u, v), 1e-9).State() == TopAbs_IN:
                samples.append({"uv": [u, v], "p": xyz(surf.Value(u, v))})
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(face, props)
        info.update({"reversed": face.Orientation() == TopAbs_REVERSED, "area": props.Mass(),
                     "samples": samples})
        out["faces"].append(info)
    inter = IntCurvesFace_ShapeIntersector()
    inter.Load(shape, 1e-9)
    centre = [0.5 * (a + b) for a, b in zip(lo, hi)]
    size = math.dist(lo, hi)
    for _ in range(60):
        d = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(x * x for x in d))
        d = [x / n for x in d]
        # From outside the bounding sphere, aimed at a random point inside the box.
        aim = [rng.uniform(a, b) for a, b in zip(lo, hi)]
        o = [a - 1.5 * size * x for a, x in zip(aim, d)]
        inter.Perform(gp_Lin(gp_Pnt(*o), gp_Dir(*d)), 0.0, 1e9)
        hits = sorted(inter.WParameter(i) for i in range(1, inter.NbPnt() + 1))
        out["rays"].append({"o": o, "d": d, "t": hits})
    return out


def main():
    if sys.argv[1] == "--grid-plate":
        shape = grid_plate()
        write_step(shape, Path(sys.argv[2]))
        print(sys.argv[2], sum(1 for _ in faces(shape)), "faces")
        return
    folder = Path(sys.argv[1])
    folder.mkdir(parents=True, exist_ok=True)
    rng = random.Random(18)
    models = {
        "filleted_box": filleted_box(),
        "holed_part": holed_part(),
        "loft": loft(),
        "revolved": revolved(),
    }
    for name, shape in models.items():
        write_step(shape, folder / f"{name}.step")
    write_assembly(folder / "assembly.step")
    for name in list(models) + ["assembly"]:
        # The reference is computed on the file read back (in mm, the
        # assembly placed), so it describes exactly what the file says.
        reader = STEPControl_Reader()
        assert reader.ReadFile(str(folder / f"{name}.step")) == IFSelect_RetDone
        reader.TransferRoots()
        shape = reader.OneShape()
        ref = reference(shape, rng)
        (folder / f"{name}.json").write_text(json.dumps(ref, indent=None, separators=(",", ":")) + "\n")
        print(name, len(ref["faces"]), "faces")


if __name__ == "__main__":
    main()
