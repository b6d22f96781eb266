# Writes the numpy-made fixtures the io tests read (run with a Python that has numpy;
# the files are committed, so the tests need no Python).
import numpy as np

K = np.array([[4000.0, 0.0, 8.0], [0.0, 4100.0, 6.0], [0.0, 0.0, 1.0]])
Rt = np.hstack([np.eye(3), np.array([[0.1], [-0.2], [30.0]])])
depth = np.arange(12 * 16, dtype=np.float32).reshape(12, 16) / 7 + 25
depth[0, :3] = np.nan
conf = np.linspace(0, 1, 12 * 16, dtype=np.float32).reshape(12, 16)
# savez (stored) with C-order float64 matrices and float32 maps, as NFH-SEM's files are.
np.savez("camera_c_order.npz", intrinsic_mat=K, extrinsic_mat=Rt, depth_map=depth, conf_map=conf)
# savez_compressed with Fortran-order arrays and float64 maps.
np.savez_compressed("camera_fortran.npz", intrinsic_mat=np.asfortranarray(K),
                    extrinsic_mat=np.asfortranarray(Rt),
                    depth_map=np.asfortranarray(depth.astype(np.float64)),
                    conf_map=np.asfortranarray(conf.astype(np.float64)))
