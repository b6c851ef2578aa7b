from setuptools import find_packages, setup

package_name = 'ywagon_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={
        package_name: ['fastdds_loopback.xml', 'fastdds_loopback_fast_discovery.xml', 'py.typed']
    },
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ywagon emulator developers',
    maintainer_email='ywagon@example.com',
    description='Shared parameter specifications, time base and node runtime of the '
    'ywagon emulator.',
    license='Apache-2.0',
)
