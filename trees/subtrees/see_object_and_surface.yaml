# See the object to fetch from where the camera looks now, then from the views on the arm's
# right and left (an open door's leaf, the arm or a cabinet's side may hide it from one
# side); then the surface to put it on (``where``: highest, lowest, largest, empty) from the
# camera view ``view`` (the place is checked from there too).  Binds ``obj`` and ``surface``.
subtree: see_object_and_surface
params: [obj, surface, where, view]
tree:
  sequence:
    children:
      - fallback:
          name: look from where the object shows
          children:
            - skill: detect_free_object
              in: {select: "'nearest'"}
              out: {obj: obj}
            - sequence:
                children:
                  - skill: lookAt
                    in: {view: "'right'"}
                  - skill: detect_free_object
                    in: {select: "'nearest'"}
                    out: {obj: obj}
            - sequence:
                children:
                  - skill: lookAt
                    in: {view: "'left'"}
                  - skill: detect_free_object
                    in: {select: "'nearest'"}
                    out: {obj: obj}
      - skill: lookAt
        in: {view: view}
      - skill: detect_surface
        in: {select: where}
        out: {surface: surface}
