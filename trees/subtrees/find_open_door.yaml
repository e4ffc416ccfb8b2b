# Find a hinged door (it may be swung open, facing away from the robot): detect_part from
# where the camera looks now, then from the views on the arm's right and left -- the side the
# open door faces sees its handle.  Binds ``part``.
subtree: find_open_door
tree:
  fallback:
    name: look from where the handle shows
    children:
      - skill: detect_part
        in: {select: "'any'", joint: "'auto'"}
        out: {part: part}
      - sequence:
          children:
            - skill: lookAt
              in: {view: "'right'"}
            - skill: detect_part
              in: {select: "'any'", joint: "'auto'"}
              out: {part: part}
      - sequence:
          children:
            - skill: lookAt
              in: {view: "'left'"}
            - skill: detect_part
              in: {select: "'any'", joint: "'auto'"}
              out: {part: part}
