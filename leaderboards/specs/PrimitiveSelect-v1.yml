# Benchmark spec of softgrasp/PrimitiveSelect-v1 (read by softgrasp_gym.leaderboard.load_spec).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
spec_version: 1
env_id: softgrasp/PrimitiveSelect-v1
env_version: 1
env_options: {}            # the task's defaults: SoftHand, arapi16 glove, floating wrist; physics v2 (the registry pins it)
root_seed: 20261721        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes); never used in development
episodes: 111             # the 111 test configurations (one per episode, drawn from its seed)
object_split:
  name: household-test
  objects:
    - household_test_box0_rough
    - household_test_ball0_rough
    - household_test_fruit0_rough
    - household_test_bar0_smooth
    - household_test_bar1_smooth
    - household_test_bar2_smooth
    - household_test_roll0_rough
    - household_test_roll1_smooth
    - household_test_cube0_smooth
    - household_test_cube1_smooth
    - household_test_cube2_smooth
    - household_test_stick0_smooth
    - household_test_stick1_smooth
    - household_test_stick2_rough
    - household_test_stick3_rough
    - household_test_flat0_smooth
    - household_test_flat1_rough
    - household_test_flat2_smooth
    - household_test_tray0_rough
    - household_test_tray1_rough
    - household_test_tray2_rough
    - household_test_bottle0_rough
    - household_test_bottle1_smooth
    - household_test_carton0_rough
metrics:
  success_rate: {direction: higher, kind: rate}
primary: success_rate
