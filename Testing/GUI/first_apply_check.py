"""Run from the ParaView GUI's Python shell by TestLightDiffusionFirstApply.xml, after the GUI's
own Apply (pqApplyBehavior) showed Wavelet -> Light Diffusion with every property left alone.

Checks that Apply made one view only (no spreadsheet for the History port), showed the output
there as a Volume coloured by Brightness, with one seed, converged. Writes its verdict to file
descriptor 2 (the shell captures sys.stdout) and ends the GUI with exit code 0 or 1: the
playback itself would wait for more events.
"""
import os

from paraview import servermanager
from paraview.simple import FindSource, GetDisplayProperties

lines, failures = [], 0


def check(ok, what):
    global failures
    lines.append(("ok  : " if ok else "FAIL: ") + what)
    failures += 0 if ok else 1


try:
    light = FindSource("LightDiffusion1")
    views = list(servermanager.ProxyManager().GetProxiesInGroup("views").values())
    names = [v.GetXMLName() for v in views]
    check(names == ["RenderView"], "Apply made one render view and nothing else (%s)" % names)
    display = GetDisplayProperties(light, views[0])
    check(display.Visibility == 1 and display.Representation == "Volume",
          "the output is shown as %s (Volume)" % display.Representation)
    check(list(display.ColorArrayName) == ["POINTS", "Brightness"],
          "coloured by %s (Brightness)" % list(display.ColorArrayName))
    fd = servermanager.Fetch(light).GetFieldData()
    value = lambda n: fd.GetAbstractArray(n).GetVariantValue(0).ToDouble()
    check(value("LightDiffusionSeedsUsed") == 1, "one seed")
    check(value("LightDiffusionConverged") == 1 and value("LightDiffusionRelativeChange") <= 1e-4,
          "converged (residual %.3g)" % value("LightDiffusionRelativeChange"))
except Exception as e:  # any error is a failure, reported
    check(False, "%s: %s" % (type(e).__name__, e))
os.write(2, ("\n".join(lines) + "\n%d failed\n" % failures).encode())
os._exit(1 if failures else 0)
