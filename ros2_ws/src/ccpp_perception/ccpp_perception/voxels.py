"""The per-point and per-voxel loops of the pipeline, compiled with numba.

An HD720 cloud has 921 600 points. As numpy expressions, range limits, the camera-to-base_link
transform and the voxel binning were three slow passes (every expression writes a 0.9 M-element
temporary); compiled, each pass is one loop over the points that writes nothing
but its result. open3d's voxel_down_sample does the same binning but needs a float64 copy of the
cloud first. The k nearest neighbours of the voxel centroids are searched on the voxel lattice
itself, ring by ring, and the few isolated ones in larger buckets: exact, and several times faster
than building and querying a k-d tree. The measurements behind each choice are in
docs/benchmark.md ("Why the per-frame path is hand-written").

The functions are cached on disk (``cache=True``): a process compiles them once, later
processes load them.
"""

from numba import njit
import numpy as np


@njit(cache=True, nogil=True)
def crop_points(points, stride, min_range, max_range, rotation, translation, low, high, out):
    """Write the kept points, in base_link, to `out`; return (count, min x, min y, min z).

    `points` is (rows, cols, 3) float32 in the camera frame, with any strides; every `stride`-th
    row and column is used. A point is kept when it is finite, its distance to the camera lies in
    [min_range, max_range] and its base_link position lies in [low, high] (inclusive, as open3d's
    crop). NaN fails every comparison, so invalid points drop out without a test of their own.
    """
    lo2, hi2 = min_range * min_range, max_range * max_range
    r00, r01, r02 = rotation[0, 0], rotation[0, 1], rotation[0, 2]
    r10, r11, r12 = rotation[1, 0], rotation[1, 1], rotation[1, 2]
    r20, r21, r22 = rotation[2, 0], rotation[2, 1], rotation[2, 2]
    t0, t1, t2 = translation[0], translation[1], translation[2]
    min_x = min_y = min_z = np.inf
    count = 0
    for row in range(0, points.shape[0], stride):
        for col in range(0, points.shape[1], stride):
            x = np.float64(points[row, col, 0])
            y = np.float64(points[row, col, 1])
            z = np.float64(points[row, col, 2])
            squared = x * x + y * y + z * z
            if not (squared >= lo2 and squared <= hi2):
                continue
            bx = r00 * x + r01 * y + r02 * z + t0
            if not (bx >= low[0] and bx <= high[0]):
                continue
            by = r10 * x + r11 * y + r12 * z + t1
            if not (by >= low[1] and by <= high[1]):
                continue
            bz = r20 * x + r21 * y + r22 * z + t2
            if not (bz >= low[2] and bz <= high[2]):
                continue
            out[count, 0] = bx
            out[count, 1] = by
            out[count, 2] = bz
            count += 1
            min_x = min(min_x, bx)
            min_y = min(min_y, by)
            min_z = min(min_z, bz)
    return count, min_x, min_y, min_z


@njit(cache=True, nogil=True)
def crop_packed_points(packed, count, min_range, max_range, rotation, translation, low, high,
                       base, kept, out):
    """crop_points for `count` points packed four float32 apart (x, y, z, then one more field).

    The ZED layout (x, y, z, rgb float32, point_step 16). With the stride fixed, the transform loop
    has no branch and compiles to vector instructions, well under half the time of the loop for
    any strides. `base` (3, count) float32 and `kept` (count,) are scratch.
    """
    lo2, hi2 = np.float32(min_range * min_range), np.float32(max_range * max_range)
    r = rotation.astype(np.float32)
    t = translation.astype(np.float32)
    l0, l1, l2 = np.float32(low[0]), np.float32(low[1]), np.float32(low[2])
    h0, h1, h2 = np.float32(high[0]), np.float32(high[1]), np.float32(high[2])
    r00, r01, r02, r10, r11, r12 = r[0, 0], r[0, 1], r[0, 2], r[1, 0], r[1, 1], r[1, 2]
    r20, r21, r22, t0, t1, t2 = r[2, 0], r[2, 1], r[2, 2], t[0], t[1], t[2]
    base_x, base_y, base_z = base[0], base[1], base[2]
    for index in range(count):
        x, y, z = packed[4 * index], packed[4 * index + 1], packed[4 * index + 2]
        bx = r00 * x + r01 * y + r02 * z + t0
        by = r10 * x + r11 * y + r12 * z + t1
        bz = r20 * x + r21 * y + r22 * z + t2
        squared = x * x + y * y + z * z
        base_x[index], base_y[index], base_z[index] = bx, by, bz
        # & rather than `and`: no branch; NaN fails every comparison.
        kept[index] = ((squared >= lo2) & (squared <= hi2) & (bx >= l0) & (bx <= h0)
                       & (by >= l1) & (by <= h1) & (bz >= l2) & (bz <= h2))
    kept_count = 0
    min_x = min_y = min_z = np.inf
    for index in range(count):
        if kept[index]:
            bx, by, bz = base_x[index], base_y[index], base_z[index]
            out[kept_count, 0], out[kept_count, 1], out[kept_count, 2] = bx, by, bz
            min_x, min_y, min_z = min(min_x, bx), min(min_y, by), min(min_z, bz)
            kept_count += 1
    return kept_count, min_x, min_y, min_z


@njit(cache=True, nogil=True)
def voxel_centroids(points, anchor, voxel_size, dims, slots, sums, counts, cells):
    """Bin base_link `points` (N, 3) into voxels from `anchor`; return the occupied count V.

    Writes, in the order the voxels were first hit, each voxel's point sum to `sums` (V, 3), its
    point count to `counts` (V,) and its flat lattice index to `cells` (V,); `slots` (a flat int32
    array over `dims`, -1 where empty) gets each occupied voxel's number. Call `release` to
    restore `slots` to -1 when done with it.

    Neighbouring pixels mostly fall into the same voxel, so a run of points in one voxel is summed
    in registers and written once: adding every point to memory made the loop five times slower
    (each addition waits for the previous one's store).
    """
    inverse = 1.0 / voxel_size
    nx, ny, nz = dims[0], dims[1], dims[2]
    used = 0
    run_flat, run_slot, run_count = -1, -1, 0
    run_x = run_y = run_z = 0.0
    for index in range(points.shape[0]):
        bx, by, bz = points[index, 0], points[index, 1], points[index, 2]
        fx = (bx - anchor[0]) * inverse
        fy = (by - anchor[1]) * inverse
        fz = (bz - anchor[2]) * inverse
        # Truncation is floor for the coordinates >= 0 that this test lets through; a libm floor
        # call per axis is slower.
        if not (fx >= 0.0 and fy >= 0.0 and fz >= 0.0):
            continue
        ix, iy, iz = int(fx), int(fy), int(fz)
        if ix >= nx or iy >= ny or iz >= nz:
            continue
        flat = (iz * ny + iy) * nx + ix
        if flat != run_flat:
            if run_slot >= 0:
                sums[run_slot, 0] += run_x
                sums[run_slot, 1] += run_y
                sums[run_slot, 2] += run_z
                counts[run_slot] += run_count
            slot = slots[flat]
            if slot < 0:
                slot = used
                slots[flat] = slot
                cells[slot] = flat
                sums[slot, 0] = 0.0
                sums[slot, 1] = 0.0
                sums[slot, 2] = 0.0
                counts[slot] = 0
                used += 1
            run_flat, run_slot, run_count = flat, slot, 0
            run_x = run_y = run_z = 0.0
        run_x += bx
        run_y += by
        run_z += bz
        run_count += 1
    if run_slot >= 0:
        sums[run_slot, 0] += run_x
        sums[run_slot, 1] += run_y
        sums[run_slot, 2] += run_z
        counts[run_slot] += run_count
    return used


@njit(cache=True, nogil=True)
def release(slots, cells, used):
    """Mark the `used` voxels listed in `cells` empty again in `slots`."""
    for index in range(used):
        slots[cells[index]] = -1


@njit(cache=True, nogil=True)
def count_inliers(points, normals, offsets, threshold):
    """Return, per plane (unit `normals` (P, 3), `offsets` (P,)), the `points` within `threshold`.

    One pass per plane that writes nothing; as numpy, the (points x planes) distance matrix and
    its comparison took three passes.
    """
    counts = np.zeros(normals.shape[0], dtype=np.int64)
    for plane in range(normals.shape[0]):
        a, b, c, d = normals[plane, 0], normals[plane, 1], normals[plane, 2], offsets[plane]
        inside = 0
        for index in range(points.shape[0]):
            distance = a * points[index, 0] + b * points[index, 1] + c * points[index, 2] + d
            inside += abs(distance) <= threshold
        counts[plane] = inside
    return counts


@njit(cache=True, nogil=True)
def _insert(best, found, k, distance):
    """Insert `distance` into the ascending `best[:found]` kept to k entries; return the count."""
    if found < k:
        position = found
        found += 1
    elif distance < best[k - 1]:
        position = k - 1
    else:
        return found
    while position > 0 and best[position - 1] > distance:
        best[position] = best[position - 1]
        position -= 1
    best[position] = distance
    return found


@njit(cache=True, nogil=True)
def _gap(step, offset, cell_size):
    """Return the least distance along one axis to a cell `step` cells away.

    `offset` is the point's position inside its own cell along that axis.
    """
    if step > 0:
        return (step - 1) * cell_size + (cell_size - offset)
    if step < 0:
        return (-step - 1) * cell_size + offset
    return 0.0


@njit(cache=True, nogil=True)
def lattice_mean_neighbour_distance(centroids, cells, slots, dims, anchor, voxel_size, k,
                                    max_ring=3):
    """Return each centroid's mean distance to its k nearest other centroids (exact).

    One centroid per voxel (`anchor` is the lattice's corner), so after the voxels up to r lattice
    steps away (Chebyshev) are searched, every other centroid lies outside that cube of voxels:
    farther than r voxel edges plus the centroid's distance to the nearest face of its own voxel.
    The search grows ring by ring and stops once the k-th nearest distance found is within that.
    Once k are found, a plane, row or voxel that cannot hold a nearer one is skipped. A centroid
    still short of that after `max_ring` rings (an isolated outlier, some 5 % of them) gets NaN,
    for mean_neighbour_distance to answer with larger cells. Clouds with k or fewer centroids
    are the caller's case (PCL keeps them whole).
    """
    count = centroids.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    result = np.empty(count)
    best = np.empty(k)  # squared distances, ascending: no square root for a rejected candidate
    for index in range(count):
        flat = cells[index]
        ix = flat % nx
        iy = (flat // nx) % ny
        iz = flat // (nx * ny)
        px, py, pz = centroids[index, 0], centroids[index, 1], centroids[index, 2]
        ox = px - (anchor[0] + ix * voxel_size)
        oy = py - (anchor[1] + iy * voxel_size)
        oz = pz - (anchor[2] + iz * voxel_size)
        slack = max(0.0, min(ox, voxel_size - ox, oy, voxel_size - oy, oz, voxel_size - oz))
        found = 0
        exact = False
        for ring in range(0, max_ring + 1):
            for dz in range(-ring, ring + 1):
                z = iz + dz
                if z < 0 or z >= nz:
                    continue
                gz = _gap(dz, oz, voxel_size)
                gz2 = gz * gz
                if found == k and gz2 >= best[k - 1]:
                    continue
                for dy in range(-ring, ring + 1):
                    y = iy + dy
                    if y < 0 or y >= ny:
                        continue
                    gy = _gap(dy, oy, voxel_size)
                    gyz2 = gz2 + gy * gy
                    if found == k and gyz2 >= best[k - 1]:
                        continue
                    on_shell = abs(dz) == ring or abs(dy) == ring
                    step = 1 if on_shell else 2 * ring
                    dx = -ring
                    while dx <= ring:
                        x = ix + dx
                        gx = _gap(dx, ox, voxel_size)
                        if 0 <= x < nx and (found < k or gyz2 + gx * gx < best[k - 1]):
                            other = slots[(z * ny + y) * nx + x]
                            if other >= 0 and other != index:
                                ex = centroids[other, 0] - px
                                ey = centroids[other, 1] - py
                                ez = centroids[other, 2] - pz
                                found = _insert(best, found, k, ex * ex + ey * ey + ez * ez)
                        dx += step if ring > 0 else 1
            if found == k and best[k - 1] <= (ring * voxel_size + slack) ** 2:
                exact = True
                break
        if not exact:
            result[index] = np.nan  # the caller searches these again in larger buckets
            continue
        total = 0.0
        for neighbour in range(found):
            total += np.sqrt(best[neighbour])
        result[index] = total / max(found, 1)
    return result


@njit(cache=True, nogil=True)
def mean_neighbour_distance(points, queries, k, cell_size, max_ring):
    """Return the mean distance of each `queries` point to its k nearest other points (exact).

    The points are bucketed into cubic cells of `cell_size` (a counting sort: each cell's points
    lie together in memory), and each query searches the cells ring by ring (Chebyshev distance
    in cells), skipping every cell, row or plane of cells that cannot hold a point nearer than
    the k-th found so far. After ring r every point not yet seen lies farther than r cells plus
    the query's distance to the nearest face of its own cell, so the search stops once the k-th
    nearest distance found is within that, or once the rings cover every cell. A query still
    short of that after `max_ring` rings (negative: no limit) gets NaN, for the caller to search
    again with larger cells. Queries in clouds of k or fewer points get NaN too.

    A k-d tree (scipy's cKDTree) costs more to build over an HD720 frame's voxel centroids than
    the whole bucket search.

    The ring search is lattice_mean_neighbour_distance's, over buckets instead of one slot per
    voxel. The two are kept apart on purpose: for the common case the slot lookup is faster, and
    a ring walk shared through a callback or generator would cost numba more than the repeated
    lines.
    """
    count = points.shape[0]
    result = np.full(queries.shape[0], np.nan)
    if count <= k:
        return result
    low = np.empty(3)
    extent = np.empty(3)
    for axis in range(3):
        low[axis] = points[:, axis].min()
        extent[axis] = points[:, axis].max() - low[axis]
    # Larger cells where the cloud is too spread out for the buckets to fit in memory (the
    # result does not depend on the cell size).
    while ((extent[0] / cell_size + 1) * (extent[1] / cell_size + 1)
           * (extent[2] / cell_size + 1)) > max(8 * count, 1 << 20):
        cell_size *= 2.0
    nx, ny, nz = (int(extent[0] / cell_size) + 1, int(extent[1] / cell_size) + 1,
                  int(extent[2] / cell_size) + 1)
    cell_of = np.empty(count, dtype=np.int64)
    starts = np.zeros(nx * ny * nz + 1, dtype=np.int64)
    for index in range(count):
        ix = min(int((points[index, 0] - low[0]) / cell_size), nx - 1)
        iy = min(int((points[index, 1] - low[1]) / cell_size), ny - 1)
        iz = min(int((points[index, 2] - low[2]) / cell_size), nz - 1)
        cell_of[index] = (iz * ny + iy) * nx + ix
        starts[cell_of[index] + 1] += 1
    for cell in range(nx * ny * nz):
        starts[cell + 1] += starts[cell]
    fill = starts[:-1].copy()
    sorted_points = np.empty((count, 3))
    original = np.empty(count, dtype=np.int64)
    for index in range(count):
        slot = fill[cell_of[index]]
        fill[cell_of[index]] += 1
        sorted_points[slot] = points[index]
        original[slot] = index
    best = np.empty(k)  # squared distances, ascending: no square root for a rejected candidate
    for query_number in range(queries.shape[0]):
        query = queries[query_number]
        px, py, pz = points[query, 0], points[query, 1], points[query, 2]
        flat = cell_of[query]
        ix, iy, iz = flat % nx, (flat // nx) % ny, flat // (nx * ny)
        ox = px - (low[0] + ix * cell_size)
        oy = py - (low[1] + iy * cell_size)
        oz = pz - (low[2] + iz * cell_size)
        slack = max(0.0, min(ox, cell_size - ox, oy, cell_size - oy, oz, cell_size - oz))
        found = 0
        ring = 0
        while True:
            for dz in range(-ring, ring + 1):
                z = iz + dz
                if z < 0 or z >= nz:
                    continue
                gz = _gap(dz, oz, cell_size)
                gz2 = gz * gz
                if found == k and gz2 >= best[k - 1]:
                    continue
                for dy in range(-ring, ring + 1):
                    y = iy + dy
                    if y < 0 or y >= ny:
                        continue
                    gy = _gap(dy, oy, cell_size)
                    gyz2 = gz2 + gy * gy
                    if found == k and gyz2 >= best[k - 1]:
                        continue
                    on_shell = abs(dz) == ring or abs(dy) == ring
                    step = 1 if on_shell or ring == 0 else 2 * ring
                    dx = -ring
                    while dx <= ring:
                        x = ix + dx
                        if 0 <= x < nx:
                            gx = _gap(dx, ox, cell_size)
                            if found < k or gyz2 + gx * gx < best[k - 1]:
                                row = (z * ny + y) * nx + x
                                for slot in range(starts[row], starts[row + 1]):
                                    if original[slot] == query:
                                        continue
                                    ex = sorted_points[slot, 0] - px
                                    ey = sorted_points[slot, 1] - py
                                    ez = sorted_points[slot, 2] - pz
                                    found = _insert(best, found, k, ex * ex + ey * ey + ez * ez)
                        dx += step
            covered = (iz - ring <= 0 and iz + ring >= nz - 1 and iy - ring <= 0
                       and iy + ring >= ny - 1 and ix - ring <= 0 and ix + ring >= nx - 1)
            if found == k and (covered or best[k - 1] <= (ring * cell_size + slack) ** 2):
                total = 0.0
                for neighbour in range(k):
                    total += np.sqrt(best[neighbour])
                result[query_number] = total / k
                break
            if covered or ring == max_ring:
                break
            ring += 1
    return result
