"""omninet: omnidirectional, height-commanded quadruped jumping (OmniNet, RA-L 2025) in batched MuJoCo."""

from setuptools import find_packages, setup

setup(
    name="omninet",
    version="0.1.0",
    description="OmniNet quadruped jumping: batched MuJoCo gymnasium envs and an rsl-rl learner with a height estimator",
    long_description=open("README.md", encoding="utf-8").read(),
    long_description_content_type="text/markdown",
    license="Apache-2.0",
    python_requires=">=3.10",
    # robots/ is installed as the package ``omninet_robots`` so the top-level namespace stays clean
    packages=[
        *find_packages(include=["omninet_gym", "omninet_gym.*", "omninet_rl", "omninet_rl.*"]),
        *("omninet_robots" + p[len("robots"):] for p in find_packages(include=["robots", "robots.*"])),
    ],
    package_dir={"omninet_robots": "robots"},
    package_data={"omninet_robots": ["*/*.xml", "*/policies/*.onnx", "*/policies/*.json", "*/policies/*.md", "*/policies/*.pt"]},
    install_requires=[
        "torch>=2.6",
        "numpy>=1.26",
        "mujoco==4.0.0",
        "gymnasium==1.4.0",
        "rsl-rl-lib==5.5.1",
        "tensordict>=0.10",
        "pytorch-kinematics==0.10.0",
        "rerun-sdk==0.41.0",
        "pyyaml>=6",
        "tensorboard>=2.14",
        "onnx>=1.17",
        "onnxscript>=0.2",
        "onnxruntime>=1.20",  # play.py runs exported / shipped ONNX policies
        "matplotlib>=3.8",  # evaluation plots
    ],
    entry_points={
        "console_scripts": [
            "omninet-train = omninet_rl.cli.train:cli",
            "omninet-play = omninet_rl.cli.play:main",
            "omninet-eval = omninet_rl.evaluate:main",
        ],
    },
    extras_require={
        "test": ["pytest>=8"],
        # linters CI runs before the tests (pyright[nodejs] brings its own Node.js, about 200 MB)
        "dev": ["ruff>=0.6", "pyright[nodejs]==1.1.390", "import-linter==2.17"],
        "video": ["imageio>=2.31", "imageio-ffmpeg>=0.5"],
        # MuJoCo Warp backend (GPU; also runs on Warp's CPU device for tests); versions pinned together
        "warp": ["mujoco-warp==4.0.0", "warp-lang==1.19.0", "mujoco==4.0.0"],
    },
    classifiers=["Programming Language :: Python :: 3", "Topic :: Scientific/Engineering :: Artificial Intelligence"],
)
