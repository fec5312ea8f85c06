"""The study's core, which running and analysing both build on: the sweep configuration
(``schema``, ``validate``, ``library``, ``config``), the grid of units and cells (``grid``), the
run folder (``runfolder``, ``integrity``, ``lock``), the finished cell (``cell``), provenance and
throughput records (``provenance``, ``throughput``) and lines for the person running a study
(``console``). It imports nothing of ``run`` or ``analyse``, and nothing of it imports JAX on
import: ``grid.cell_key`` and ``provenance.machine_name`` import it when called, and
``validate(check_modules=True)`` through ``library``.
"""
