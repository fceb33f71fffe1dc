"""The patent's method: template, eigenspace, quantiser, B-tree index, database, matcher.

Everything here works on silhouette clips and template vectors; where the
silhouettes come from (a ring of virtual cameras or real footage) is the
business of :mod:`..footage` and the Blender side.
"""
