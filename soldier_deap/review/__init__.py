"""Review: what a behaviour does, and what a run did.

Test rates (:mod:`.testing`), battle logs and replays (:mod:`.battle_log`,
:mod:`.replay`, :mod:`.ascii`), how fights begin (:mod:`.engagements`),
listings with hit counts (:mod:`.listing`), introns and simplification
(:mod:`.introns`), a program against its hand-made edits (:mod:`.edits`),
pictures of programs (:mod:`.tree_picture`) and plots of runs (:mod:`.plots`).
"""
