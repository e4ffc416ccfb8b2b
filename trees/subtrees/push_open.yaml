# Push a hinged part (a cabinet or microwave door), pulled part of the way open and let go,
# on round to ``swing`` deg from behind its leaf with the closed hand, then go home.  The door
# ``part`` is sensed again first (sensePart; detect_part when it is not seen again): it may
# have swung on by itself after the let-go, and is then only checked.  After the push the hand
# backs off the leaf along its fingers (6 cm, or 3 when the folded elbow meets its limit) and
# the arm goes home.  A push that fails ends in a safe retreat and the abort ``what`` (the
# failed action's reason is reported with it).
# Starts with the hand empty at ``start``.
subtree: push_open
params: [start, swing, what]
tree:
  fallback:
    name: push open or abort
    children:
      - sequence:
          name: push open and go home
          children:
            - fallback:
                name: sense the part again
                children:
                  - skill: sensePart
                    in: {part: part}
                    out: {part_now: part}
                  - retry:
                      times: 2
                      child:
                        skill: detect_part
                        in: {select: "'any'", joint: "'auto'"}
                        out: {part: part}
            - skill: updatePartScene
              in: {part: part}
            - fallback:
                name: push unless open already
                children:
                  - sequence:
                      name: push
                      children:
                        - action: pushArticulated(part, gripper, start, push_pre, push_end, push_in, push_arc, swing)
                        - fallback:
                            name: back off the leaf
                            children:
                              - action: withdraw(gripper, push_end, push_off, push_back, 0.06)
                              - action: withdraw(gripper, push_end, push_off, push_back, 0.03)
                  - skill: partOpened
                    in: {part: part}
            - retry:
                times: 3
                name: home after the push
                child: {include: {file: safe_retreat.yaml}}
      - sequence:
          name: abort unpushed
          children:
            - fallback:
                children:
                  - retry:
                      times: 2
                      child: {include: {file: safe_retreat.yaml}}
                  - wait: 0
            - skill: abort
              in: {message: what}
