"""OpenSim in and out (docs/opensim.md).

- **In**: :func:`import_muscle_db` builds a VM Studio muscle database from an OpenSim model's muscles
  (``vm-studio import-osim``; mapping in :mod:`vm_studio.osim.mapping`, spec 3.1, 3.2, FSE of 1.1).
- **Out**: :func:`write_sto` / :func:`write_simulation_sto` write OpenSim Storage files (.sto) that
  ``opensim.Storage`` and ``opensim.TimeSeriesTable`` read; :func:`write_mot` writes motions.
- **Motion**: :func:`path_length_from_motion` computes a muscle's musculotendon length (m) at each frame
  of a .mot with OpenSim, the path input of the VM block (spec 5.1).

The ``opensim`` package is optional: this package imports without it, and the functions that need it
raise :class:`OpenSimUnavailableError` ("OpenSim import needs the opensim package: pip install opensim").
Writing .sto/.mot files needs only numpy.
"""

from vm_studio.osim._opensim import INSTALL_HINT, OpenSimUnavailableError, require_opensim
from vm_studio.osim.mapping import (
    CompositionEntry,
    ImportOptions,
    OpenSimMuscle,
    default_composition,
    map_muscle,
    tendon_length_at_force_l0t,
)
from vm_studio.osim.model_import import ImportResult, import_muscle_db, read_opensim_muscles, save_imported
from vm_studio.osim.motion import opensim_muscle_name, path_length_from_motion, path_length_input
from vm_studio.osim.storage_files import write_mot, write_simulation_sto, write_sto

__all__ = [
    "INSTALL_HINT",
    "CompositionEntry",
    "ImportOptions",
    "ImportResult",
    "OpenSimMuscle",
    "OpenSimUnavailableError",
    "default_composition",
    "import_muscle_db",
    "map_muscle",
    "opensim_muscle_name",
    "path_length_from_motion",
    "path_length_input",
    "read_opensim_muscles",
    "require_opensim",
    "save_imported",
    "tendon_length_at_force_l0t",
    "write_mot",
    "write_simulation_sto",
    "write_sto",
]
