# Benchmark spec of softgrasp/SlipHold-v0 (read by softgrasp_gym.leaderboard.load_spec).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
spec_version: 1
env_id: softgrasp/SlipHold-v0
env_version: 0
env_options: {}            # the task's defaults: averta17 glove, 200-700 g, default scenario mix
root_seed: 20261213        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes)
episodes: 100
object_split:
  name: held-by-top-grasp  # the objects the scripted top grasp lifts (SlipHold's default set)
  objects: [cylinder_rough, handle_sphere_rough, handle_cylinder_rough]
metrics:
  success_rate: {direction: higher, kind: rate}
  drop_rate: {direction: lower, kind: rate}
  crush_rate: {direction: lower, kind: rate}
  mean_effort: {direction: lower, kind: mean}
  mean_return: {direction: higher, kind: mean}
primary: success_rate
