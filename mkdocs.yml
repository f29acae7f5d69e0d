site_name: psdtrace
site_description: Contour recovery by touch with encoders and an optical PSD
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
hooks:
  - tools/mkdocs_hooks.py
nav:
  - Home: index.md
  - Tasks:
      - Describing your robot: robot.md
      - Device firmware: firmware.md
      - Reliability (nothing lost): reliability.md
      - "Deburring: CAD target to tool path": deburring.md
      - Calibrating on a real robot: calibration.md
      - Design studies (sweeps): sweeps.md
      - Online estimate and fusion: fusion.md
  - Reference:
      - PSD signal chain: reference/psd.md
      - Calibration map: reference/calibration-map.md
      - Backlash: reference/backlash.md
      - Kinematics: reference/kinematics.md
      - Force follower: reference/follower.md
      - Simulated world: reference/sim.md
      - Recovery: reference/recovery.md
      - Fusion: reference/fusion-reference.md
      - Metrics: reference/metrics.md
      - Plotting: reference/plotting.md
      - Hardware: reference/hardware.md
      - Wire protocol: protocol.md
      - The demo: reference/demo.md
      - Simulation: reference/simulation.md
      - Configuration: reference/configuration.md
      - Recording format: reference/recording.md
      - Units: reference/units.md
      - Benchmarks: reference/benchmarks.md
