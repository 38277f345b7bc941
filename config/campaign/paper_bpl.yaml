# The paper's experiment (paper.yaml) through the BPL protocol: start
# undertow_bpl_emulator --config config/bpl/emulator.yaml first (or point
# gateway_bpl.yaml at a real Reach arm). Its only difference from paper.yaml:
extends: paper.yaml
campaign:
  gateway_config: ../gateway/gateway_bpl.yaml   # the gateway core on the BPL backend (a Reach arm, or undertow_bpl_emulator)
