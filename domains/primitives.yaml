# The primitives a primitive plan may use (`adl-exec run --plan`), like the list a VLM emits in
# the affordance seed's Fig. 7: ['Open_drawer()', 'grasp(mug)', 'move_to(shelf)', 'release()'].
# Each primitive: its arguments and their kinds (an `object` or `surface` name of the lists
# below), its symbolic preconditions and effects (atoms over the arguments, `held` (the object
# last grasped) and `target` (the surface last moved to)), checked for the whole list before
# anything moves, and the subtree that runs it with its parameters: literals, or `$arg` (the
# name given), `$arg.select` (its selector below), `$held`, `$target`, `$next_target` (the
# surface of the next move_to).  A primitive without a subtree only changes the plan's
# state (move_to binds the target the release puts the object on).
domain: adl.yaml                  # the actions the subtrees use
world: ../worlds/kitchen.yaml     # the default world of a plan (--world overrides)
robot_init: [Empty(gripper), At(gripper, home)]   # the generated tree's init
init: [Empty(gripper)]            # the plan's symbolic state before its first step
objects:            # names a plan may grasp -> detect_free_object's select
  mug: nearest
  bowl: largest
  bottle: nearest
surfaces:           # names a plan may move to -> detect_surface's select
  shelf: highest
  table: lowest
primitives:
  grasp:
    args: {obj: object}
    pre: [Empty(gripper)]
    effects: [not Empty(gripper), In(obj, gripper)]
    sets: {held: obj}
    subtree: ../trees/primitives/pick.yaml
    # the surface it goes to (the next move_to's) is perceived with it, for the pick's scene
    params: {obj: $obj, select: $obj.select, surface: $next_target, where: $next_target.select}
  move_to:
    args: {place: surface}
    pre: [In(held, gripper)]
    effects: [Over(held, place)]
    sets: {target: place}
  release:
    args: {}
    pre: [In(held, gripper), Over(held, target)]
    effects: [Empty(gripper), not In(held, gripper), Placed(held, target)]
    subtree: ../trees/primitives/place.yaml
    params: {obj: $held, surface: $target}
  Open_drawer:
    args: {}
    pre: [Empty(gripper)]
    effects: [Opened(drawer)]
    subtree: ../trees/affordance/subtrees/open_from_memory.yaml
    params: {task: "'open the drawer'", what: "'the plan could not open the drawer'",
             slide: 0.30, swing: 75}
  Open_cabinet:
    args: {}
    pre: [Empty(gripper)]
    effects: [Opened(cabinet)]
    subtree: ../trees/affordance/subtrees/swing_open_from_memory.yaml
    params: {task: "'open the cabinet'", what: "'the plan could not open the cabinet'",
             swing: 72}
  Open_microwave:
    args: {}
    pre: [Empty(gripper)]
    effects: [Opened(microwave)]
    subtree: ../trees/affordance/subtrees/swing_open_from_memory.yaml
    params: {task: "'open the microwave'", what: "'the plan could not open the microwave'",
             swing: 72}
