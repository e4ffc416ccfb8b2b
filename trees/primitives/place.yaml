# Primitives move_to(surface) + release() of a primitive plan: put the held ``obj`` upright on
# ``surface`` (perceived when it was grasped) and let go -- the place action plans the move
# above the spot, the lowering and the retreat before anything moves (isPlacePossible) -- then
# go home.  Planned again once if its check fails; a safe stop with the reason otherwise.
subtree: primitive_place
params: [obj, surface]
tree:
  sequence:
    name: place and go home
    children:
      - fallback:
          name: place or abort
          children:
            - retry:
                times: 2
                name: place
                child:
                  action: place(obj, surface, gripper, picked, placed, traj2, lower2, retreat2)
            - skill: abort
              in: {message: "'the plan could not put the object down'"}
      - fallback:
          name: go home or abort
          children:
            - action: moveTo(gripper, placed, home, traj3)
            - retry:
                times: 3
                name: retreat home
                child: {include: {file: ../subtrees/safe_retreat.yaml}}
            - skill: abort
              in: {message: "'returning home failed after the object was placed'"}
