#!/usr/bin/env bash
# Creates the PyTorch venv of the PPO-update reference benchmark
# (tests/python/bench_ppo_torch.py): torch from PyPI, run on the CPU only.
# The venv lives outside the clone ($AUV_TORCH_VENV, default ~/.cache/auv/torch-venv),
# apart from the test venv; nothing is done when it already imports the pinned torch.
# Source it to get AUV_TORCH_VENV exported, or run it to just install.
#
# PyPI has no CPU-only torch for linux x86_64: its wheel is the CUDA build, whose
# libraries are linked against the CUDA runtime libraries (cudart, cublas, cudnn,
# nccl, ...), so `import torch` fails without them, GPU or not. They are installed
# here --no-deps, only those torch's shared objects need to load (the list torch's
# own __init__ preloads); torch's other dependencies that are not needed on the CPU
# (triton, cuda-bindings, the cuda-toolkit meta-package, nvtx) are left out.
# About 2.5 GB to download, 4.3 GB installed.
set -euo pipefail
export AUV_TORCH_VENV=${AUV_TORCH_VENV:-$HOME/.cache/auv/torch-venv}
torch_version=2.15.0
if [ -x "$AUV_TORCH_VENV/bin/python" ] && "$AUV_TORCH_VENV/bin/python" -c \
    "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '$torch_version')" \
    2>/dev/null; then
    return 0 2>/dev/null || exit 0
fi
echo "setup_torch_venv: installing torch $torch_version (CPU use) in $AUV_TORCH_VENV" >&2
python3.11 -m venv "$AUV_TORCH_VENV"
pip=("$AUV_TORCH_VENV/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir --no-deps)
# torch itself (the 514 MiB CUDA-build wheel) and its pure-Python dependencies.
"${pip[@]}" \
    torch==$torch_version \
    filelock==4.5.2 \
    typing-extensions==4.16.0 \
    sympy==1.14.0 \
    mpmath==1.3.0 \
    networkx==3.6.1 \
    jinja2==3.1.6 \
    markupsafe==3.0.4 \
    fsspec==2026.9.0 \
    numpy==2.4.6
# The CUDA libraries torch's shared objects are linked against (versions as torch
# 2.15.0's metadata pins them).
"${pip[@]}" \
    nvidia-cuda-runtime==13.2.86 \
    nvidia-cublas==13.4.1.3 \
    nvidia-cudnn-cu13==9.26.0.51 \
    nvidia-cuda-nvrtc==13.2.86 \
    nvidia-cuda-cupti==13.2.86 \
    nvidia-cufft==12.2.0.57 \
    nvidia-nvjitlink==13.2.86 \
    nvidia-cusparse==12.7.10.12 \
    nvidia-cusparselt-cu13==0.8.1 \
    nvidia-cusolver==12.2.0.11 \
    nvidia-nccl-cu13==2.30.7 \
    nvidia-nvshmem-cu13==3.7.2 \
    nvidia-cufile==1.17.1.22
"$AUV_TORCH_VENV/bin/python" -c "import torch; torch.ones(2) @ torch.ones(2)" \
    || { echo "setup_torch_venv: torch in $AUV_TORCH_VENV does not import; delete it and rerun" >&2; exit 1; }
