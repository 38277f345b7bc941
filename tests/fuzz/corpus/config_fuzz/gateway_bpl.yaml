# Gateway core on the Reach BPL backend (undertow::bpl::BplBackend), pointed at the
# BPL arm emulator on loopback (tools/bpl_emulator with config/bpl/emulator.yaml).
# For a real arm see common/bpl/README.md.
gateway:
  backend: bpl             # hardware backend by name (registerBplBackend() must have run)
  clock: fast              # fast (deterministic, as fast as possible) | realtime (wall clock)
  hold_time_s: 0.5         # safe hold after an abort: FF off, PD to the abort position, current limited
  realtime_priority: 0     # realtime clock only: SCHED_FIFO priority 1..99 of the loop (0 = normal scheduler)
  lock_memory: false       # realtime clock only: mlockall before the loop
  bpl:
    transport: udp                     # udp | serial
    udp:
      host: 127.0.0.1                  # the emulator on loopback (a Bravo 7 ships as 192.168.2.3)
      port: 6789                       # Bravo default
    device_ids: [5, 4, 3]              # joint 1 (yaw, base), joint 2, joint 3 -> BPL device ids
    state: heartbeat                   # heartbeat (HEARTBEAT_SET/FREQUENCY) | request (REQUEST per write)
    heartbeat_hz: 250                  # 1 .. 255 Hz
    sync: lockstep                     # lockstep: read() waits for the state of the last demand (emulator lock-step mode)
    state_timeout_s: 0.5               # silent arm -> Error
    activate_timeout_s: 2.0
    demand_timeout_s: 0.2              # current mode without a demand for this long -> position hold (watchdog)
    start:                             # settling at each trial start (position mode)
      position_tolerance_rad: 0.01
      velocity_tolerance_rad_s: 0.05
      settle_time_s: 0.0
      settle_timeout_s: 5.0
