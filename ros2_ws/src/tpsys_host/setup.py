from glob import glob

from setuptools import find_packages, setup

package_name = 'tpsys_host'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/rigs', glob('rigs/*.yaml')),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ywagon emulator developers',
    maintainer_email='ywagon@example.com',
    description='TPSys host: scenarios, metrics, recorder, in-process loop, orchestrator.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'host = tpsys_host.host_node:main',
            'recorder = tpsys_host.recorder_node:main',
            'orchestrate = tpsys_host.orchestrator:main',
            'simulate = tpsys_host.simulation:main',
            'bag = tpsys_host.bag_tool:main',
            'fit = tpsys_host.calibration:main',
            'report = tpsys_host.report:main',
            'identify = tpsys_host.identify_tool:main',
        ]
    },
)
