# --- BPL codec (pure)
undertow_add_gtest(bpl_codec_test SOURCES codec_test.cpp
  LIBS undertow::bpl
  LABELS unit TIMEOUT 60)

# --- transports: serial over a pty pair, UDP on loopback
undertow_add_gtest(bpl_transport_test SOURCES transport_test.cpp
  LIBS undertow::bpl
  LABELS unit TIMEOUT 60)

# --- BPL backend against the emulator process (loopback UDP, pty)
undertow_add_gtest(bpl_backend_test SOURCES backend_test.cpp
  LIBS undertow::bpl_backend undertow::mujoco_backend undertow::config
  LABELS integration TIMEOUT 120)
undertow_test_uses_bpl_emulator(bpl_backend_test)

# --- hostile and broken input on the BPL path (scripted arm, emulator process)
undertow_add_gtest(bpl_hostile_test SOURCES hostile_test.cpp
  LIBS undertow::bpl_backend undertow::gateway_core undertow::config
  LABELS integration TIMEOUT 120)
undertow_test_uses_bpl_emulator(bpl_hostile_test)

# --- registration by linking the object library only
undertow_add_gtest(bpl_autoregister_test SOURCES autoregister_test.cpp
  LIBS undertow::bpl_autoregister undertow::gateway_core
  LABELS unit TIMEOUT 30)

# --- the whole campaign through BPL (emulator on 127.0.0.1:6789) vs the direct MuJoCo backend
undertow_add_gtest(bpl_campaign_test SOURCES campaign_test.cpp
  LIBS undertow::bpl_backend undertow::in_process_executor undertow::mujoco_autoregister undertow::config
  LABELS integration slow TIMEOUT 600)
undertow_test_uses_bpl_emulator(bpl_campaign_test)

# --- property: a campaign through a lossy link (drops, duplicates, cuts, bit flips) gives the clean
# result or a reason, never hangs, never commands a non-finite value
undertow_add_gtest(bpl_lossy_link_test SOURCES lossy_link_test.cpp
  LIBS undertow::bpl_backend undertow::in_process_executor undertow::mujoco_autoregister undertow::config
  LABELS integration TIMEOUT 600)
undertow_test_uses_bpl_emulator(bpl_lossy_link_test)

# The decoder's libFuzzer target (decoder_fuzz.cpp, corpus/) is built and run by tests/fuzz.
