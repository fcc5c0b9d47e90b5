"""The browser side of flightloop: a viser 3D view of the flight fed from the Zenoh bus.

``web.viewer`` is the node (``flightloop view``); ``web.aeroplane_mesh`` builds the aeroplanes drawn in
it (one per aircraft class), ``web.platform_view`` the motion platform beside them, and ``web.scene``
holds the one conversion from NED / body FRD into the browser's world.
"""
