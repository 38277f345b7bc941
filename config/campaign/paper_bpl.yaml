# The paper's experiment (paper.yaml) through the BPL protocol: start
# bpl-emulator --config config/bpl/emulator.yaml first (or point
# gateway_bpl.yaml at a real Reach arm). Its only difference from paper.yaml:
extends: paper.yaml
campaign:
  gateway_config: ../gateway/gateway_bpl.yaml   # the gateway core on the BPL backend (a Reach arm, or bpl-emulator)
