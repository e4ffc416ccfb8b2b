# Push the hinged door ``part`` (found and left open) shut, then go home.  Each of three
# attempts starts from a safe pose and senses the door where the last one left it
# (sensePart: a safe retreat clears the world model, and a door a few degrees ajar detected
# afresh would look closed; trees/subtrees/find_open_door.yaml when it is not seen again).
# The closed hand pushes the leaf's outer face near its free edge round its hinge until the
# door meets its stop (pushClosed); a push that ends short first backs the hand off the leaf
# it touches (a safe retreat may not touch it) and looks again: closed after all, or on to
# the next attempt.  Aborts with ``what`` when the door stays open.
subtree: close_hinged
params: [what]
tree:
  sequence:
    name: close and go home
    children:
      - fallback:
          name: close or abort
          children:
            - retry:
                times: 3
                name: attempts
                child:
                  sequence:
                    name: attempt
                    children:
                      - include: {file: safe_retreat.yaml, name: start safe}
                      - include: {file: sense_door_again.yaml}
                      - fallback:
                          name: push closed unless closed
                          children:
                            - skill: partClosed
                              in: {part: part}
                            - sequence:
                                name: push closed
                                children:
                                  - action: pushClosed(part, gripper, home, push_pre, push_end, push_in, push_arc, 0)
                                  - fallback:
                                      children:
                                        - action: withdraw(gripper, push_end, push_off, push_back, 0.06)
                                        - action: withdraw(gripper, push_end, push_off, push_back, 0.03)
                            - sequence:
                                name: back the hand off the leaf, then look
                                children:
                                  - fallback:
                                      children:
                                        - condition: ArmAt(home)
                                        - sequence:
                                            children:
                                              - skill: isWithdrawPossible
                                                in: {distance: 0.06}
                                                out: {traj: push_back, end: push_off}
                                              - skill: execute
                                                in: {traj: push_back}
                                        - wait: 0
                                  - condition: Closed(part)
            - sequence:
                name: abort unclosed
                children:
                  - fallback:
                      children:
                        - retry:
                            times: 2
                            child: {include: {file: safe_retreat.yaml}}
                        - wait: 0
                  - skill: abort
                    in: {message: what}
      - fallback:
          name: go home or abort
          children:
            - retry:
                times: 3
                name: retreat home
                child: {include: {file: safe_retreat.yaml}}
            - skill: abort
              in: {message: "'the arm could not get home after closing the door'"}
