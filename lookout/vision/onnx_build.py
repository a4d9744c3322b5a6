"""A small helper for writing ONNX graphs node by node from numpy weights."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 17


class GraphBuilder:
    """Accumulates nodes and initialisers; `model()` returns a checked ONNX model."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.nodes: list[onnx.NodeProto] = []
        self.initializers: list[onnx.TensorProto] = []
        self._count = 0

    def fresh(self, hint: str) -> str:
        """A new unique tensor name."""
        self._count += 1
        return f"{hint}_{self._count}"

    def const(self, hint: str, value: npt.NDArray[Any]) -> str:
        """Add `value` as an initialiser and return its name."""
        name = self.fresh(hint)
        self.initializers.append(numpy_helper.from_array(np.ascontiguousarray(value), name))
        return name

    def op(self, op_type: str, inputs: list[str], hint: str = "", **attrs: Any) -> str:
        """Add one single-output node and return its output name."""
        out = self.fresh(hint or op_type.lower())
        self.nodes.append(helper.make_node(op_type, inputs, [out], **attrs))
        return out

    def conv(
        self,
        x: str,
        weight: npt.NDArray[np.float32],
        bias: npt.NDArray[np.float32],
        stride: int,
        pad: int,
        group: int = 1,
    ) -> str:
        """A 2-D convolution (OIHW weight) with symmetric padding `pad` and a bias."""
        kh, kw = weight.shape[2:]
        w = self.const("w", weight.astype(np.float32))
        b = self.const("b", bias.astype(np.float32))
        return self.op(
            "Conv",
            [x, w, b],
            "conv",
            kernel_shape=[int(kh), int(kw)],
            strides=[stride, stride],
            pads=[pad, pad, pad, pad],
            group=group,
        )

    def model(
        self,
        inputs: list[tuple[str, int]],
        outputs: list[tuple[str, int]],
        metadata: dict[str, str] | None = None,
    ) -> onnx.ModelProto:
        """The finished model: float NCHW inputs (name, channels) and outputs (name, rank), batch dynamic."""
        graph_inputs = [
            helper.make_tensor_value_info(name, TensorProto.FLOAT, ["batch", channels, "height", "width"])
            for name, channels in inputs
        ]
        graph_outputs = [
            helper.make_tensor_value_info(
                name, TensorProto.FLOAT, ["batch", *(f"{name}_{d}" for d in range(1, rank))]
            )
            for name, rank in outputs
        ]
        graph = helper.make_graph(self.nodes, self.name, graph_inputs, graph_outputs, self.initializers)
        model = helper.make_model(
            graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="lookout"
        )
        model.ir_version = 8
        for key, value in (metadata or {}).items():
            entry = model.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.checker.check_model(model)
        return model
