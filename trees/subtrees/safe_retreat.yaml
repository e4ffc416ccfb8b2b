# Retreat to a safe pose from wherever the arm stopped: let go, back the hand out along its
# approach axis, plan home from the measured configuration and go there; then the symbolic
# state is reset to match (gripper empty, arm home).  At home already, it only opens the hand.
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
                  - skill: isMotionPossible
                    in: {start: here, goal: home}
                    out: {traj: go_home}
                  - skill: execute
                    in: {traj: go_home}
      - reset_state: [Empty(gripper), At(gripper, home)]
