#!/usr/bin/python3
"""VTK 9.1 peer of bench_render: renders the same airway mesh along the same
camera path at the same size, offscreen (needs an X server: run it under
xvfb-run), reading every frame back like endoguide does.

usage: vtk_render_peer.py MESH.vtp CAMERAS.txt WIDTH HEIGHT
CAMERAS.txt: one camera per line: px py pz fx fy fz ux uy uz vertical_fov_deg
Prints one line: frames=N seconds=S fps=F triangles=T renderer=...
"""
import sys
import time

import vtk


def main():
    mesh, cams, width, height = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(mesh)
    reader.Update()
    poly = reader.GetOutput()
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputData(poly)
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(0.90, 0.46, 0.40)
    actor.GetProperty().BackfaceCullingOff()
    ren = vtk.vtkRenderer()
    ren.AddActor(actor)
    ren.SetBackground(0, 0, 0)
    ren.LightFollowCameraOn()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(width, height)
    path = [list(map(float, line.split())) for line in open(cams) if line.strip()]
    cam = ren.GetActiveCamera()
    pixels = vtk.vtkUnsignedCharArray()

    def frame(c):
        cam.SetPosition(*c[0:3])
        cam.SetFocalPoint(*c[3:6])
        cam.SetViewUp(*c[6:9])
        cam.SetViewAngle(c[9])
        cam.SetClippingRange(0.3, 600)
        win.Render()
        win.GetRGBACharPixelData(0, 0, width - 1, height - 1, 0, pixels)

    frame(path[0])  # first frame uploads the mesh
    t0 = time.perf_counter()
    for c in path:
        frame(c)
    s = time.perf_counter() - t0
    print("frames=%d seconds=%.4f fps=%.3f triangles=%d renderer=%s" % (
        len(path), s, len(path) / s, poly.GetNumberOfPolys(),
        win.ReportCapabilities().split("OpenGL renderer string:")[1].split("\n")[0].strip()
        if "OpenGL renderer string:" in win.ReportCapabilities() else "?"))


if __name__ == "__main__":
    main()
