"""Commands of the project under test, shared by the test modules: the release builds next to
$QUADFORM_BIN (tests/run builds the binaries and the examples once and exports it), else
`cargo run --release`."""

import os
from pathlib import Path


def quadform_cmd():
    """The `quadform` command line."""
    env = os.environ.get("QUADFORM_BIN")
    if env:
        return [env]
    return ["cargo", "run", "--quiet", "--release", "-p", "quadform-tuner", "--bin", "quadform",
            "--"]


def rust_example(name):
    """The command running the Rust example `name` of quadform-model."""
    binary = os.environ.get("QUADFORM_BIN")
    if binary:
        built = Path(binary).resolve().parent / "examples" / name
        if built.is_file():
            return [str(built)]
    return ["cargo", "run", "--quiet", "--release", "-p", "quadform-model", "--example", name,
            "--"]
