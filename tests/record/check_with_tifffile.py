#!/usr/bin/env python3
"""Reads a multiscope recording with tifffile (Debian's python3-tifffile), a
reader we did not write, and checks it against what the test recorded.

  check_with_tifffile.py DIR EXPECTED.json

EXPECTED.json: {"CAMERA": {"size": [w, h], "physical_size_um": [x, y],
"bigtiff": bool, "planes": [{"t_s", "position_um": [x, y, z] | null,
"exposure_s": s | null, "sum": pixel sum}]}}. Numbers are compared exactly:
the OME-XML must carry every double as it was. Prints one line per camera;
exits 1 with the first disagreement.
"""
import json
import pathlib
import sys
import xml.etree.ElementTree as ET

import tifffile

NS = {"ome": "http://www.openmicroscopy.org/Schemas/OME/2016-06"}


def fail(msg):
    print("tifffile check: " + msg)
    sys.exit(1)


def check_camera(path, name, want):
    with tifffile.TiffFile(path) as tif:
        if not tif.is_ome:
            fail(f"{path}: tifffile does not see an OME-TIFF")
        if tif.is_bigtiff != want["bigtiff"]:
            fail(f"{path}: bigtiff {tif.is_bigtiff}, expected {want['bigtiff']}")
        root = ET.fromstring(tif.ome_metadata)
        image = root.find("ome:Image", NS)
        if image is None or image.get("Name") != name:
            fail(f"{path}: no Image named {name}")
        pixels = image.find("ome:Pixels", NS)
        n = len(want["planes"])
        w, h = want["size"]
        if (int(pixels.get("SizeX")), int(pixels.get("SizeY")), int(pixels.get("SizeT"))) != (w, h, n):
            fail(f"{path}: Pixels size {pixels.get('SizeX')}x{pixels.get('SizeY')}x{pixels.get('SizeT')}, "
                 f"expected {w}x{h}x{n}")
        for axis, value in zip("XY", want["physical_size_um"]):
            if float(pixels.get("PhysicalSize" + axis)) != value or pixels.get("PhysicalSize" + axis + "Unit") != "\u00b5m":
                fail(f"{path}: PhysicalSize{axis} {pixels.get('PhysicalSize' + axis)}, expected {value!r} um")
        planes = pixels.findall("ome:Plane", NS)
        if len(planes) != n or len(tif.pages) != n:
            fail(f"{path}: {len(planes)} planes and {len(tif.pages)} pages, expected {n}")
        data = tif.series[0].asarray().reshape(n, h, w)
        for t, (p, e) in enumerate(zip(planes, want["planes"])):
            if int(p.get("TheT")) != t or float(p.get("DeltaT")) != e["t_s"] or p.get("DeltaTUnit") != "s":
                fail(f"{path}: plane {t}: DeltaT {p.get('DeltaT')} {p.get('DeltaTUnit')}, expected {e['t_s']!r} s")
            pos = e["position_um"]
            got = [p.get("Position" + a) for a in "XYZ"]
            if pos is None:
                if any(g is not None for g in got):
                    fail(f"{path}: plane {t}: a position {got} where none was recorded")
            elif [float(g) for g in got] != pos or any(p.get("Position" + a + "Unit") != "\u00b5m" for a in "XYZ"):
                fail(f"{path}: plane {t}: position {got}, expected {pos!r} um")
            exp = p.get("ExposureTime")
            if (exp is None) != (e["exposure_s"] is None) or (exp is not None and float(exp) != e["exposure_s"]):
                fail(f"{path}: plane {t}: ExposureTime {exp}, expected {e['exposure_s']!r}")
            if int(data[t].sum(dtype="int64")) != e["sum"]:
                fail(f"{path}: plane {t}: pixel sum {int(data[t].sum())}, expected {e['sum']}")
        print(f"tifffile {tifffile.__version__}: {name}: OME-TIFF{' (BigTIFF)' if tif.is_bigtiff else ''}, "
              f"{n} planes of {w}x{h}, times, positions and pixels as recorded")


def main():
    if len(sys.argv) != 3:
        fail("usage: check_with_tifffile.py DIR EXPECTED.json")
    folder = pathlib.Path(sys.argv[1])
    expected = json.loads(pathlib.Path(sys.argv[2]).read_text())
    for name, want in expected.items():
        check_camera(folder / (name + ".ome.tif"), name, want)


if __name__ == "__main__":
    main()
