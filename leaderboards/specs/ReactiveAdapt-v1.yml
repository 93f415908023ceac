# Benchmark spec of softgrasp/ReactiveAdapt-v1 (read by softgrasp_gym.leaderboard.load_spec).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
spec_version: 1
env_id: softgrasp/ReactiveAdapt-v1
env_version: 1
env_options: {}            # the task's defaults: SoftHand, arapi16 glove, floating wrist; physics v2 (the registry pins it)
root_seed: 20261722        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes); never used in development
episodes: 111             # the 111 test configurations (one per episode on the test objects labelled Top, Top-left, Top-right or Lateral)
object_split:
  name: household-test-covariation
  objects:
    - household_test_box0_rough
    - household_test_ball0_rough
    - household_test_fruit0_rough
    - household_test_bar0_smooth
    - household_test_bar1_smooth
    - household_test_bar2_smooth
    - household_test_roll0_rough
    - household_test_roll1_smooth
    - household_test_bottle0_rough
    - household_test_bottle1_smooth
    - household_test_carton0_rough
metrics:
  success_rate: {direction: higher, kind: rate}
primary: success_rate
