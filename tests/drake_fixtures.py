"""Test helpers shared by the Drake-side generator tests (Python and FMU generators alike)."""

from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from drake_gait.systems import OUTPUT_PORTS


def logged_diagram(gen, source):
    """``gen`` fed by ``source``; every output and the speed logged at each sample time."""
    builder = DiagramBuilder()
    builder.AddSystem(gen)
    builder.AddSystem(source)
    builder.Connect(source.get_output_port(), gen.get_input_port())
    logs = {}
    for name, size in OUTPUT_PORTS:
        logs[name] = builder.AddSystem(VectorLogSink(size, gen.gait_params.sample_period))
        builder.Connect(gen.GetOutputPort(name), logs[name].get_input_port())
    logs["speed"] = builder.AddSystem(VectorLogSink(1, gen.gait_params.sample_period))
    builder.Connect(source.get_output_port(), logs["speed"].get_input_port())
    return builder.Build(), logs
