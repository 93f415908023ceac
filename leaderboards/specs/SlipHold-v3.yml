# Benchmark spec of softgrasp/SlipHold-v3 (read by softgrasp_gym.leaderboard.load_spec).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
spec_version: 1
env_id: softgrasp/SlipHold-v3
env_version: 3
env_options: {}            # the task's defaults: SlipHold-v2's task on physics v2 (the compliant pads)
root_seed: 20261217        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes); never used in development
episodes: 200              # as v2's: 95 % intervals of about +-6 points at 80 %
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
