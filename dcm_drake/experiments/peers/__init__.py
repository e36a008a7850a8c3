"""Peers of our controllers, measured on the same robot and states (optional extra ``peers``).

:mod:`.tsid_qp` builds TSID's inverse-dynamics QP (pinocchio + eiquadprog) with the
closest equivalents of the force-mapping QP's tasks; :mod:`.bench_qp` replays the
states of a walk through both and tabulates the solve times. Nothing here is imported
by the rest of the package: TSID is needed only when these modules are used.
"""
