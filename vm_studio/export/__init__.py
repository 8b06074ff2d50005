"""Exporters: compiled muscles to artefacts that run without VM Studio.

- :mod:`vm_studio.export.package`: a self-contained Python block package (``export_blocks``,
  ``update_export``), with :mod:`~vm_studio.export.naming` (safe module/class names),
  :mod:`~vm_studio.export.templates` (generated files), :mod:`~vm_studio.export.literal` (exact
  parameter literals) and :mod:`~vm_studio.export.block_cli` (the blocks' command line, copied into
  every export as ``_vm_cli.py``).
- :mod:`vm_studio.export.cli_export`: the ``vm-studio export`` subcommand.
- :mod:`vm_studio.export.fmu`: FMUs.
"""

from vm_studio.export.naming import class_name, module_name
from vm_studio.export.package import ExportError, ExportReport, export_blocks, update_export

__all__ = ["ExportError", "ExportReport", "class_name", "export_blocks", "module_name", "update_export"]
