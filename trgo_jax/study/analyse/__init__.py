"""Analysing a study from its run folder: the report (``report``, ``overview``, ``sections``,
``tables``, ``quality_tables``, ``paper``), comparing two folders (``compare``) and publishing one
(``publish``), and what they compute on the cells: grouping and costs to a level (``results``),
the Table III analogue (``speedup``), paired tests and effect sizes (``stats``, ``comparison``,
``equivalence``, ``budget``), fixed targets and Table III both ways (``analysis``), normalised
fronts and their quality (``fronts``, ``quality``). It builds on ``core``, never reaches ``run``,
and nothing it imports imports JAX.
"""
