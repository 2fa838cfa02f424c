"""The workflow's entry points, one module per stage, one function per rule.

Every entry point takes the rule's named ``input``, ``output`` and ``params`` (Snakemake's objects, or
any objects with the same attributes, e.g. :class:`types.SimpleNamespace`), reads its inputs, calls the
science in the package and writes its outputs atomically.  A rule script only unpacks Snakemake's
objects and calls one of them (:func:`mrcascade.workflow_support.run_rule`).
"""
