# Get the mug from the cabinet (worlds/cabinet_mug.yaml): open the cabinet's door (pulled by
# its handle to 25 deg, let go, pushed on to 60 from behind its leaf, as in open_cabinet.yaml:
# this cabinet stands nearer the arm than the floor cabinet; a knob pulled to 35 deg put the
# wrist at its limit, and a push to 65 folded the elbow to its limit), take the mug standing
# inside out through the opening, put it upright on the table in front of the user (the
# lowest surface in view from the camera's `table` view), go home and push the door shut (as
# in close_cabinet.yaml).  Only generic skills: the door is the part detect_part finds, the
# mug the object detect_free_object finds inside (a cabinet's top covers it,
# skills/perception/free_object.py), and the planning scene holds the open carcass hollow
# (skills/manipulation/scene.py), so the hand may reach in.
# Recovery: each phase as in its own task's tree -- three attempts, each from a safe pose
# (the door sensed again where it stands first: a safe retreat clears the world model),
# perception retried on its own from the views on either side; each phase aborts with its
# own reason; the cleanup opens the gripper, forgets the held object and clears the allowed
# contacts whatever happens.
task: get_mug_from_cabinet
description: Open the cabinet, take the mug out, put it on the table in front of the user, close the cabinet.
triggers: ["get me the mug from the cabinet", "get the mug from the cabinet",
           "fetch the mug from the cabinet", "bring me the mug from the cabinet",
           "please get me the mug from the cabinet"]
domain: ../domains/adl.yaml
world: ../worlds/cabinet_mug.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: get the mug from the cabinet safely
    child:
      sequence:
        name: open, take the mug out, put it down, close
        children:
          - fallback:
              name: open cabinet or abort
              children:
                - retry:
                    times: 3
                    name: attempts
                    child:
                      sequence:
                        name: attempt
                        children:
                          - include: {file: subtrees/safe_retreat.yaml, name: start safe}
                          - retry:
                              times: 3
                              name: perceive
                              child: {include: {file: subtrees/find_open_door.yaml}}
                          - skill: updatePartScene
                            in: {part: part}
                          - action: grasp(part, gripper, home, pose2, traj1)
                          - action: openArticulated(part, gripper, pose2, pose3, traj2, 0.30, 25)
                - sequence:
                    name: abort unopened
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: subtrees/safe_retreat.yaml}}
                            - wait: 0
                      - skill: abort
                        in: {message: "'the cabinet could not be opened'"}
          - fallback:
              name: let go or abort
              children:
                - fallback:
                    name: back off the handle
                    children:
                      - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.08)
                      - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.04)
                      - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.02)
                - sequence:
                    children:
                      - retry:
                          times: 3
                          child: {include: {file: subtrees/safe_retreat.yaml}}
                      - skill: abort
                        in: {message: "'letting go of the cabinet handle failed'"}
          - include:
              file: subtrees/push_open.yaml
              params: {start: pose4, swing: 60, what: "'the cabinet door could not be pushed open'"}
          - include:
              file: subtrees/fetch_from_part.yaml
              params: {obj: mug, surface: table, where: "'lowest'", view: "'table'",
                       unpicked: "'the mug could not be taken out of the cabinet'",
                       unplaced: "'the mug could not be put on the table'"}
          - include:
              file: subtrees/close_hinged.yaml
              params: {what: "'the cabinet door could not be closed'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
