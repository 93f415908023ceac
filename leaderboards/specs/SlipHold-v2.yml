# Benchmark spec of softgrasp/SlipHold-v2 (read by softgrasp_gym.leaderboard.load_spec).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
spec_version: 1
env_id: softgrasp/SlipHold-v2
env_version: 2
env_options: {}            # the task's defaults: physics v1, slewed grip, ramped disturbances after a quiet hold
root_seed: 20261216        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes); never used in development
episodes: 200              # twice v0's: 95 % intervals of about +-6 points at 80 %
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
