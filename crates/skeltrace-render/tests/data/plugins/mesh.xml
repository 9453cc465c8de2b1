<!-- What exported scenes are made of: an OBJ mesh with vertex normals and texture coordinates
     (torus.obj, written by scripts/mitsuba_plugin_reference.py) twice, textured diffuse and
     a two-sided rough gold, beside a smooth silver sphere, under a Radiance HDR environment
     map (sky.hdr, with the "#?RGBE" signature Mitsuba writes) mirrored and turned by a
     to_world matrix. -->
<scene version="3.0.0">
	<default name="sky_scale" value="0.8"/>
	<include filename="room.xml"/>
	<emitter type="envmap">
		<string name="filename" value="sky.hdr"/>
		<float name="scale" value="$sky_scale"/>
		<transform name="to_world">
			<matrix value="-0.866 0 0.5 0  0 1 0 0  0.5 0 0.866 0  0 0 0 1"/>
		</transform>
	</emitter>
	<shape type="obj">
		<string name="filename" value="torus.obj"/>
		<transform name="to_world">
			<rotate x="1" angle="60"/>
			<translate x="-1.3" y="0.65" z="0.3"/>
		</transform>
		<bsdf type="diffuse">
			<texture type="bitmap" name="reflectance">
				<string name="filename" value="tiles.png"/>
			</texture>
		</bsdf>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus.obj"/>
		<transform name="to_world">
			<translate x="1.2" y="0.22" z="0.2"/>
		</transform>
		<bsdf type="twosided">
			<bsdf type="roughconductor">
				<string name="distribution" value="ggx"/>
				<float name="alpha" value="0.15"/>
				<string name="material" value="Au"/>
			</bsdf>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0" y="0.5" z="-0.5"/>
		<float name="radius" value="0.5"/>
		<bsdf type="conductor">
			<string name="material" value="Ag"/>
		</bsdf>
	</shape>
</scene>
