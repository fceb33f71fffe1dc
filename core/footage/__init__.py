"""Real footage: silhouettes, capture windows, segments, footage entries (claim 3).

The one path from a video to matched segments: :mod:`.video` (decoding) →
:mod:`.silhouettes` → :mod:`.windows` → :mod:`.capture`, driven by
:mod:`.service`; footage entries (:mod:`.entries`) go through the same windows.
"""
