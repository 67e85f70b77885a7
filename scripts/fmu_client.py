"""Opening an FMU of rehabsim with FMPy's low-level API, as scripts/fmu_cable_leg.py and
scripts/fmu_sixbar.py do."""

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def open_fmu(path, name, stop_s, rrd=None):
    """Instantiates and initialises the FMU at `path` for a run to `stop_s` (writing `rrd` when
    given); returns the instance, its value references by name and its model description."""
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    if rrd:
        fmu.setString([vr["rrd"]], [rrd])
    fmu.setupExperiment(startTime=0.0, stopTime=stop_s)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, vr, md
