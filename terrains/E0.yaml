# E0: flat ground (the source terrain of the paper).
description: flat ground
