"""Functions that build Drake diagrams (no global state: each call builds a new one)."""


def connect_walking_pipeline(builder, source, state_machine, generator) -> None:
    """Footstep source -> walking state machine -> DCM trajectory generator (Fig. 16)."""
    builder.Connect(source.GetOutputPort("footstep_plan"), state_machine.GetInputPort("footstep_plan"))
    for name in ("phase", "time_in_phase", "support", "previewed_steps"):
        builder.Connect(state_machine.GetOutputPort(name), generator.GetInputPort(name))
