"""The tool qualification kit: requirements, their validation suite and the qualification report.

Owns requirements.toml (every promise SSM-REQ-NNN, the source of docs/requirements.md), the
validation cases (closed-form robots, hand-computed bounds, generated damaged and hostile logs;
ground truth independent of the engine), and `ssmcheck qualify`'s document (qualification.json,
index.html). It exercises the tool only through its command line (a `Runner` given by the CLI
or a real process): of ssmcheck it imports only the package root (version, location) and reads
the verdict schema shipped in ssmcheck.report as data; numpy, mcap and mcap-ros2-support write
the inputs, jsonschema checks the documents. Nothing in ssmcheck imports this package but cli/qualify.
"""
