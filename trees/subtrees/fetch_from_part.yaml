# Take the object standing inside an opened part (a cabinet, a microwave: the door ``part``,
# hinged and open) out through the opening and put it upright on the surface ``where``
# selects, seen from the camera view ``view`` (trees/subtrees/see_object_and_surface.yaml),
# then go home and point the camera back at its default view.  Each of three pick
# attempts starts from a safe pose with an empty hand, senses the door where it stands (a
# safe retreat clears the world model; the planning scene holds the carcass hollow behind
# it and its leaf where it is), looks for the object and the surface, and plans the whole
# pick again.  The door is sensed again before the carry (a pick may nudge it, a pushed door
# may swing on); the place is planned again once, from where a failed carry stopped the arm,
# and a place whose retreat failed after letting go is checked by sensing: placed after all.
# Each phase aborts with its own reason.
subtree: fetch_from_part
params: [obj, surface, where, view, unpicked, unplaced]
tree:
  sequence:
    name: take it out, put it down, go home
    children:
      - fallback:
          name: pick or abort
          children:
            - retry:
                times: 3
                name: pick attempts
                child:
                  sequence:
                    name: pick attempt
                    children:
                      - include: {file: safe_retreat.yaml, name: start safe}
                      - skill: forgetHeld
                      - include: {file: sense_door_again.yaml}
                      - retry:
                          times: 2
                          name: perceive
                          child:
                            include:
                              file: see_object_and_surface.yaml
                              params: {obj: obj, surface: surface, where: where, view: view}
                      - skill: updatePickScene
                        in: {obj: obj, surface: surface}
                      - action: pick(obj, gripper, home, grasp1, pose2, traj1, lift1)
            - sequence:
                name: abort unpicked
                children:
                  - fallback:
                      children:
                        - retry:
                            times: 2
                            child: {include: {file: safe_retreat.yaml}}
                        - wait: 0
                  - skill: abort
                    in: {message: unpicked}
      - fallback:
          name: place or abort
          children:
            - retry:
                times: 2
                name: place
                child:
                  sequence:
                    children:
                      - skill: currentPose     # where a failed carry stopped the arm
                        out: {pose: pose2}
                      - fallback:
                          name: sense the door again
                          children:
                            - sequence:
                                children:
                                  - skill: lookAt
                                    in: {view: "'default'"}
                                  - skill: sensePart
                                    in: {part: part}
                                    out: {part_now: part}
                                  - skill: updatePartScene
                                    in: {part: part}
                            - wait: 0
                      - skill: lookAt
                        in: {view: view}
                      - action: place(obj, surface, gripper, pose2, pose3, traj2, lower2, retreat2)
            - condition: Placed(obj, surface)      # let go, and only the retreat failed
            - skill: abort
              in: {message: unplaced}
      - fallback:
          name: go home or abort
          children:
            - action: moveTo(gripper, pose3, home, traj3)
            - retry:
                times: 3
                name: retreat home
                child: {include: {file: safe_retreat.yaml}}
            - skill: abort
              in: {message: "'returning home failed after the object was put down'"}
      - skill: lookAt
        in: {view: "'default'"}
