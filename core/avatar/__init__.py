"""The avatar: its bone layout (:mod:`.rig`), body (:mod:`.body`), posing and motion library."""
