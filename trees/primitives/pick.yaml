# Primitive grasp(obj) of a primitive plan (adl-exec run --plan): from a safe pose with an
# empty hand, perceive the object (``select``) and the surface it will go to (``where``), put
# them in the planning scene and pick the object up, as trees/put_mug_on_shelf.yaml does; three
# attempts, then a safe stop with the reason.  Ends holding ``obj`` at ``picked``.
subtree: primitive_pick
params: [obj, surface, select, where]
tree:
  fallback:
    name: grasp or abort
    children:
      - retry:
          times: 3
          name: attempts
          child:
            sequence:
              name: attempt
              children:
                - include: {file: ../subtrees/safe_retreat.yaml, name: start safe}
                - skill: forgetHeld
                - retry:
                    times: 3
                    name: perceive
                    child:
                      sequence:
                        children:
                          - skill: detect_free_object
                            in: {select: select}
                            out: {obj: obj}
                          - skill: detect_surface
                            in: {select: where}
                            out: {surface: surface}
                - skill: updatePickScene
                  in: {obj: obj, surface: surface}
                - action: pick(obj, gripper, home, grasp1, picked, traj1, lift1)
      - sequence:
          name: abort ungrasped
          children:
            - fallback:
                children:
                  - retry:
                      times: 2
                      child: {include: {file: ../subtrees/safe_retreat.yaml}}
                  - wait: 0
            - skill: abort
              in: {message: "'the plan could not grasp the object'"}
