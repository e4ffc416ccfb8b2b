# Retreat to a safe pose from wherever the arm stopped: let go, re-sense the door when one
# was perceived (its plane in the depth image; the planning scene's door and handle move to
# where it stands), back the hand out along its approach axis, plan home from the measured
# configuration and go there -- if no way home is free (an unexpected contact is remembered
# in the scene for a few seconds), wait 2 s and plan again; then the symbolic state is reset
# to match (gripper empty, arm home).  At home already, it only opens the hand.
subtree: safe_retreat
tree:
  sequence:
    name: retreat to a safe pose
    children:
      - skill: openGripper
        in: {gripper: gripper}
      - fallback:
          name: arm home?
          children:
            - condition: ArmAt(home)
            - sequence:
                name: back off and go home
                children:
                  - fallback:
                      name: re-sense the door if one was seen
                      children:
                        - skill: senseDoor
                          out: {door_now: door_now, angle: door_angle}
                        - wait: 0
                  - skill: currentPose
                    out: {pose: here}
                  - fallback:
                      name: back off if possible
                      children:
                        - sequence:
                            children:
                              - skill: isRetreatPossible
                                in: {start: here, distance: 0.06}
                                out: {traj: back_off, end: backed_off}
                              - skill: execute
                                in: {traj: back_off}
                        - wait: 0
                  - skill: currentPose
                    out: {pose: here}
                  - fallback:
                      name: plan home
                      children:
                        - skill: isMotionPossible
                          in: {start: here, goal: home}
                          out: {traj: go_home}
                        - sequence:
                            name: wait for the way to clear
                            children:
                              - wait: {seconds: 2.0}
                              - skill: isMotionPossible
                                in: {start: here, goal: home}
                                out: {traj: go_home}
                  - skill: execute
                    in: {traj: go_home}
      - reset_state: [Empty(gripper), At(gripper, home)]
