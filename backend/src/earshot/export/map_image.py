"""The map image as hector_geotiff writes it: an RGB TIFF and its ESRI world file (.tfw).

The TIFF is `picture.render`'s image (LADAR map, sound heatmap, victims as numbered red
circles), LZW-compressed. The world file places it in the map frame, x east and y north,
in metres, so that GIS tools and the RoboCup mapping judges' viewers overlay it.
"""

from __future__ import annotations

import io

from earshot.export.picture import MapPicture, render
from earshot.export.victims import VictimExport


def map_tiff(export: VictimExport, picture: MapPicture) -> bytes:
    """The picture with the export's victims (all but rejected ones) as an RGB TIFF file."""
    buffer = io.BytesIO()
    render(picture, export.victims).save(buffer, format="TIFF", compression="tiff_lzw")
    return buffer.getvalue()


def world_file(picture: MapPicture) -> str:
    """The ESRI world file of the picture's TIFF: six lines, no rotation.

    Pixel size in x, rotation 0, rotation 0, minus the pixel size in y, then the x and y
    of the centre of the upper-left pixel, in metres. A pixel (column, row) centre is at
    x = C + A·column, y = F + E·row.
    """
    frame = picture.frame()
    half_m = frame.pixel_m / 2.0
    numbers = (
        frame.pixel_m,
        0.0,
        0.0,
        -frame.pixel_m,
        frame.left_m + half_m,
        frame.top_m - half_m,
    )
    return "".join(f"{number:.10f}\n" for number in numbers)
