"""Checks an ONNX file from `rhyloc export` against its parity vectors in other runtimes.

    pip install onnx onnxruntime openvino
    python3 scripts/check_onnx.py assets/policies/rhy_inc.onnx

Prints the largest |difference| from rhyloc's own actions for onnxruntime (batch 8 and 1)
and, if installed, OpenVINO in f32 and in its CPU default precision.
"""
import json
import sys

import numpy as np
import onnx
import onnxruntime as ort

path = sys.argv[1]
model = onnx.load(path)
onnx.checker.check_model(model, full_check=True)
print("onnx.checker ok; opset", model.opset_import[0].version,
      "nodes", [n.op_type for n in model.graph.node])
parity = json.load(open(path + ".json"))
obs = np.array(parity["obs"], dtype=np.float32)
want = np.array(parity["action"], dtype=np.float32)

sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
got = sess.run(["action"], {"obs": obs})[0]
print(f"onnxruntime {ort.__version__}: batch {len(obs)} max |diff| {np.abs(got - want).max():.2e}")
got1 = sess.run(["action"], {"obs": obs[:1]})[0]
print(f"onnxruntime {ort.__version__}: batch 1 max |diff| {np.abs(got1 - want[:1]).max():.2e}")

try:
    import openvino as ov
except ImportError:
    print("openvino not installed: skipped")
    sys.exit(0)
core = ov.Core()
default = core.get_property("CPU", "INFERENCE_PRECISION_HINT")
for hint in ("f32", None):
    cfg = {"INFERENCE_PRECISION_HINT": hint} if hint else {}
    compiled = core.compile_model(core.read_model(path), "CPU", cfg)
    got = compiled(obs)[compiled.output(0)]
    print(f"openvino {ov.__version__} ({hint or f'default: {default}'}): max |diff| {np.abs(got - want).max():.2e}")
